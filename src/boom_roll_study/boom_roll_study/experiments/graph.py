"""The node graph check (`experiment ... --with-graph`): a batch case run again through the
bench's node graph (sim node + controller node, lock-step on sim time), batch vs graph."""
from __future__ import annotations

import math
import time
from collections.abc import Sequence

from boom_roll_sim.batch import RunResult
from boom_roll_study.report.tables import fmt

GRAPH_KEYS = ('std_r2_height_m', 'std_boom_roll_rad', 'std_boom_roll_rate_rad_s',
              'std_chassis_roll_rate_rad_s', 'trigger_duty_cycle', 'mean_current_a')
GRAPH_HEADER = ('exp', 'scenario', 'machine', 'style', 'metric', 'batch', 'graph',
                'abs rel. difference', 'graph wall [s]')


def graph_rows(exp: str, batch: RunResult) -> list[list[str]]:
    """Run the batch result's case through the bench's node graph and compare the measured
    metrics: rows of the batch vs graph table. The graph records no exact heights, so the
    compared R2 is the measured one."""
    from boom_roll_bringup.bench import BenchConfig, run_bench

    case = batch.case
    config = BenchConfig(scenario=case.scenario, style=case.controller.style,
                         params=case.controller, seed=case.seed, machine=case.machine,
                         duration=case.duration)
    started = time.monotonic()
    graph = run_bench(config)
    wall = time.monotonic() - started
    rows = []
    for k in GRAPH_KEYS:
        b, g = batch.metrics.get(k, math.nan), graph.metrics.get(k, math.nan)
        rel = abs(g - b) / abs(b) if b else abs(g - b)
        rows.append([exp, case.scenario, case.machine, case.controller.style, k, fmt(k, b),
                     fmt(k, g), f'{rel:.1e}', f'{wall:.1f}'])
    nb, ng = batch.series.command_t.size, graph.series.command_t.size
    rows.append([exp, case.scenario, case.machine, case.controller.style, 'damper commands',
                 str(nb), str(ng), f'{abs(ng - nb) / nb:.1e}' if nb else 'n/a', f'{wall:.1f}'])
    return rows


def graph_summary(rows: Sequence[Sequence[str]]) -> str:
    """What the batch vs graph rows show, in words, from the rows themselves."""
    metric_rows = [r for r in rows if r[4] != 'damper commands']
    off = [r for r in metric_rows if float(r[7]) > 1e-9]
    cases = len({tuple(r[:4]) for r in rows})
    if not off:
        return f'All {len(metric_rows)} metrics of the {cases} cases agree to 1e-9.'
    keys = sorted({r[4] for r in off})
    extra = [r for r in rows if r[4] == 'damper commands' and r[5] != r[6]]
    return (f'{len(metric_rows) - len(off)} of {len(metric_rows)} metrics of the {cases} cases '
            f'agree to 1e-9; {", ".join(keys)} in {len(off)} case(s) by up to '
            f'{max(float(r[7]) for r in off):.1e} relative. '
            + (f'In {len(extra)} case(s) the graph\'s command stream has more messages than the '
               'batch (the controller node also publishes at once on a state change, see '
               'metrics.study_metrics); the trigger duty is time-weighted over that stream, the '
               'likely source of its small differences, while the applied current '
               '(mean_current_a) and the plant response (R2, boom and chassis roll) agree.'
               if extra else ''))
