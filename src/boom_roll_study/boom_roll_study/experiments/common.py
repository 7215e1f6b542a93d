"""What the experiments share: the two machines (or one named), which R2 a scenario reports, the study's
controller settings, the run cache (`Context`), the summary helpers, and the fixed text of
the sections (docs/experiments.md)."""
from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from boom_roll_common.damper import RATE_MAX_NS_M, RATE_MIN_NS_M
from boom_roll_controller.params import CHASSIS_STYLES, ControllerParams
from boom_roll_sim.batch import Case, RunResult, run_batch
from boom_roll_sim.machine import load_machine
from boom_roll_study.experiments.graph import graph_rows
from boom_roll_study.report.analysis import group_table
from boom_roll_study.report.errors import ReportError
from boom_roll_study.report.tables import fmt

DEG = 180.0 / math.pi

# --- machines and height metrics ----------------------------------------------------------

# The test machine as built (10 Hz GPS roll, 0.1 s old, rate differenced) and the study's
# recommended upgrade (100 Hz IMU, 0.01 s, measured rate): docs/model.md, Sensors.
MACHINES = {'GPS': '30m', 'IMU': '30m_imu'}
MACHINE_TEXT = {'GPS': 'GPS (`30m`, 10 Hz)', 'IMU': 'IMU (`30m_imu`, 100 Hz)'}


def machine_set(name: str | None) -> tuple[dict[str, str], dict[str, str]]:
    """(machines, their labels) the experiments run on: the GPS and IMU machines above, or
    with `name` that one machine alone (under the role 'GPS', its sensor named from its file).

    Raises MachineError (naming the known machines) for a machine that does not load."""
    if name is None:
        return dict(MACHINES), dict(MACHINE_TEXT)
    imu = load_machine(name).imu_enabled
    return {'GPS': name}, {'GPS': f'{"IMU" if imu else "GPS"} (`{name}`, {100 if imu else 10} Hz)'}

EXACT_R2 = 'exact_std_r2_height_m'
MEASURED_R2 = 'std_r2_height_m'
# Scenarios whose motion takes R2 out of the ultrasonic range at 0 A (about a quarter of the
# sine samples, 5-12 % on the step, the release and the ramp): the StDev of the in-range samples
# would hide the error, so R2 is the model's exact height there, as the study's 2D model
# measured it and as tests/sim/test_closed_loop_findings.py does. Elsewhere (wing raise,
# terrain: no dropouts, and the study's figures there are the machine's and the field's) R2 is
# the ultrasonic reading, out-of-range samples excluded and counted.
EXACT_PREFIXES = ('sine_', 'step_', 'release_', 'ramp')


def uses_exact_r2(scenario: str) -> bool:
    return scenario.startswith(EXACT_PREFIXES)


def r2_key(scenario: str) -> str:
    """The metrics key of StDev R2 this project reports for `scenario`."""
    return EXACT_R2 if uses_exact_r2(scenario) else MEASURED_R2


def r2_source(scenario: str) -> str:
    return ('exact (model truth, 100 Hz)' if uses_exact_r2(scenario)
            else 'measured (ultrasonic 20 Hz, out-of-range excluded)')


def exact_std_r2(result: RunResult) -> float:
    """Sample StDev (m) of the exact R2 height over the result's window; the same selection
    as tests/sim/test_closed_loop_findings.py. NaN without truth."""
    s = result.series
    if s.truth_t is None or s.truth_heights is None or 'R2' not in s.height_names:
        return math.nan
    t0, t1 = result.window
    w = (s.truth_t >= t0) & (s.truth_t <= t1)
    h = s.truth_heights[w, s.height_names.index('R2')]
    return float(np.std(h, ddof=1)) if h.size > 1 else math.nan


def with_exact_r2(result: RunResult) -> RunResult:
    return replace(result, metrics={**result.metrics, EXACT_R2: exact_std_r2(result)})


# --- controller settings of the study ------------------------------------------------------

CONSTANT = ControllerParams(style='constant', default_current=0.0)
CONSTANT_2A = ControllerParams(style='constant', default_current=2.0)
STYLE5_SIM = ControllerParams(style='5', triggered_current=2.0, hold_time=0.5, ramp_time=0.5)
STYLE5_FIELD = ControllerParams(style='5', triggered_current=2.0, hold_time=0.5, ramp_time=0.1,
                                chassis_rate_deadband=math.radians(0.5))
SKYHOOK = ControllerParams(style='skyhook', skyhook_mode='continuous', skyhook_gain=60e3,
                           default_current=0.0, triggered_current=2.0)
# The study's chassis trigger styles 2-6 (the controller's chassis styles without skyhook).
STUDY_STYLES = tuple(s for s in CHASSIS_STYLES if s != 'skyhook')


def chassis_style(style: str, hold: float = 0.5, ramp: float = 0.5) -> ControllerParams:
    return ControllerParams(style=style, triggered_current=2.0, hold_time=hold, ramp_time=ramp)


def wing_rate(rate_kNs_m: float) -> tuple[ControllerParams, float]:
    """Wing trigger at `rate_kNs_m`, limited to what the MR damper table can give
    (5-123 kN*s/m); returns the params and the rate applied (kN*s/m)."""
    applied = min(max(rate_kNs_m, RATE_MIN_NS_M / 1e3), RATE_MAX_NS_M / 1e3)
    return ControllerParams(style='wing', wing_triggered_rate_kNs_m=applied), applied


# --- running ----------------------------------------------------------------------------

@dataclass
class Context:
    quick: bool
    replicates: int
    results_dir: Path
    progress: bool = True
    with_graph: bool = False
    cache: dict[Case, RunResult] = field(default_factory=dict)
    graph_rows: list[list[str]] = field(default_factory=list)
    # role ('GPS', 'IMU') -> machine name, and its label in the text (machine_set)
    machines: dict[str, str] = field(default_factory=lambda: dict(MACHINES))
    machine_text: dict[str, str] = field(default_factory=lambda: dict(MACHINE_TEXT))

    @property
    def machine(self) -> str:
        """The machine of the experiments that run on one (the first role's)."""
        return next(iter(self.machines.values()))

    def on_machines(self) -> str:
        """'both machines', or the one machine's label when this run has one."""
        return 'both machines' if len(self.machines) > 1 else self.machine_text[next(iter(self.machines))]

    def role(self, name: str) -> str:
        """The machine of role `name`, the first role's when this run has no such role."""
        return self.machines.get(name, self.machine)

    def run(self, cases: Sequence[Case]) -> list[RunResult]:
        """run_batch on the cases not run before in this process (experiments share cases);
        the exact heights are recorded only for the scenarios whose R2 is reported exact."""
        todo = list(dict.fromkeys(c for c in cases if c not in self.cache))
        for truth in (True, False):
            part = [c for c in todo if uses_exact_r2(c.scenario) == truth]
            if part:
                for c, r in zip(part, run_batch(part, progress=self.progress, truth=truth),
                                strict=True):
                    self.cache[c] = with_exact_r2(r)
        return [self.cache[c] for c in cases]

    def seeds(self) -> range:
        return range(self.replicates)

    def png(self, name: str) -> tuple[Path, str]:
        """(file path, path relative to docs/) of a figure."""
        self.results_dir.mkdir(parents=True, exist_ok=True)
        return self.results_dir / name, f'{self.results_dir.name}/{name}'

    def graph_case(self, exp: str, case: Case) -> None:
        """With --with-graph: run `case` through the bench's node graph and keep batch vs graph."""
        if self.with_graph:
            self.graph_rows.extend(graph_rows(exp, self.run([case])[0]))


# --- summaries ----------------------------------------------------------------------------

def mean_of(results: Sequence[RunResult], key: str) -> float:
    v = np.array([r.metrics.get(key, math.nan) for r in results], dtype=float)
    return float(np.nanmean(v)) if np.any(np.isfinite(v)) else math.nan


def change(new: float, base: float) -> float:
    """Relative change (fraction); NaN when undefined."""
    return (new - base) / base if base and math.isfinite(base) and math.isfinite(new) else math.nan


def pct(new: float, base: float) -> str:
    c = change(new, base)
    return 'n/a' if math.isnan(c) else f'{c * 100:+.0f} %'


def mm(v: float) -> str:
    return fmt(MEASURED_R2, v)


def shown(key: str) -> str:
    """The key whose display unit `key` takes: the exact R2 is shown as the measured one."""
    return MEASURED_R2 if key == EXACT_R2 else key


def compare(groups: dict[str, list[RunResult]], key: str) -> Any:
    t = group_table({g: [r.metrics for r in rs] for g, rs in groups.items()}, (key,))
    return t.comparisons.get(key)


def ci_text(groups: dict[str, list[RunResult]], key: str) -> dict[str, str]:
    c = compare(groups, key)
    out = {g: 'n/a' for g in groups}
    if c:
        k = shown(key)
        for s in c.summaries:
            out[s.name] = (f'{fmt(k, s.mean)} +- {fmt(k, s.sigma)} '
                           f'[{fmt(k, s.ci_low)}, {fmt(k, s.ci_high)}] {c.letters[s.name]}'
                           if s.n > 1 else fmt(k, s.mean))
    return out


def dropout_note(results: Sequence[RunResult]) -> str:
    """How many of the runs whose R2 is the measured one lost R2 samples out of range."""
    measured = [r for r in results if not uses_exact_r2(r.case.scenario)]
    lost = [r for r in measured if r.metrics.get('r2_dropouts', 0.0) > 0]
    if not measured:
        return ''
    if not lost:
        return f' No R2 dropouts in the {len(measured)} runs with measured R2.'
    return (f' R2 out of range in {len(lost)} of the {len(measured)} runs with measured R2 '
            f'(up to {max(r.metrics["r2_dropouts"] for r in lost):.0f} samples, excluded).')


# --- the fixed text -----------------------------------------------------------------------

TEXT_FILE = 'experiments.md'
_SECTION = re.compile(r'^<!-- text: (\S+) -->$', re.MULTILINE)


def source_docs_dir() -> Path:
    """The source tree's docs/ (next to src/), else ./docs."""
    for parent in Path(__file__).resolve().parents:
        if (parent / 'docs').is_dir() and (parent / 'src').is_dir():
            return parent / 'docs'
    return Path.cwd() / 'docs'


def _text_files() -> list[Path]:
    """Where the experiments' text is: beside this module (package data; docs/experiments.md in
    the workspace is a symlink to it)."""
    return [Path(__file__).with_name(TEXT_FILE)]


@cache
def _sections() -> dict[str, str]:
    places = _text_files()
    for path in places:
        if path.is_file():
            parts = _SECTION.split(path.read_text(encoding='utf-8'))
            return {key: body.strip('\n') for key, body in zip(parts[1::2], parts[2::2], strict=True)}
    raise ReportError(f'the experiments\' text {TEXT_FILE} not found (looked in '
                      f'{", ".join(map(str, places))})')


def block(key: str) -> str:
    """The section `key` of docs/experiments.md as written (Markdown, line breaks kept)."""
    sections = _sections()
    if key not in sections:
        raise ReportError(f'{TEXT_FILE}: no section <!-- text: {key} --> (has {", ".join(sections)})')
    return sections[key]


def text(key: str) -> str:
    """The section `key` of docs/experiments.md as one paragraph (its lines joined)."""
    return ' '.join(line.strip() for line in block(key).splitlines() if line.strip())
