"""`experiment field-plan`: the plan from two arms' passes, a short run end to end, and bad
input refused in one line with exit 2."""
from __future__ import annotations

import re

import pytest

from boom_roll_study.experiments.cli import main as experiment
from boom_roll_study.experiments.field_plan import make_plan, pooled_sd, spread_bounds
from boom_roll_study.experiments.power import PowerError, detectable_effect, passes_needed


def test_the_plan_takes_the_change_of_means_and_the_pooled_spread() -> None:
    base = [0.230, 0.240, 0.250, 0.260]  # m, StDev R2 per pass
    pre = [0.200, 0.215, 0.225, 0.240]
    sd = pooled_sd(base, pre)
    assert sd == pytest.approx(0.015)  # variances 500/3 and 850/3 mm^2, pooled 225 mm^2
    p = make_plan(base, pre, None, 4, 0.05, 0.8)
    assert p.change == pytest.approx(-0.025)
    assert p.effect == pytest.approx(0.025 / sd)
    assert p.needed == passes_needed(0.025 / sd)
    assert p.detectable == pytest.approx(detectable_effect(4) * sd)
    assert p.spread_source == 'model, 4 seeds'
    assert p.shows is (p.needed is not None and p.needed <= 4)
    # the spread from 4 + 4 passes is uncertain: fewer passes at its low bound, more at its high
    lo, hi = p.needed_range
    assert lo is not None and hi is not None and lo <= p.needed <= hi and lo < hi


def test_the_spreads_confidence_bounds_are_chi_square() -> None:
    # df 18: chi2 0.975 / 0.025 quantiles 31.526 / 8.231 (standard tables)
    lo, hi = spread_bounds(1.0, 18)
    assert lo == pytest.approx((18 / 31.526) ** 0.5, rel=1e-4)
    assert hi == pytest.approx((18 / 8.231) ** 0.5, rel=1e-4)


def test_a_measured_spread_replaces_the_models() -> None:
    p = make_plan([0.23, 0.24], [0.20, 0.21], 0.005, 4, 0.05, 0.8)
    assert p.spread == 0.005 and p.spread_source == 'measured' and p.spread_df == 0
    assert p.effect == pytest.approx(6.0)
    assert p.shows and p.needed == 2
    with pytest.raises(PowerError, match=r'at least 2 passes per arm \(got 1, 2\)'):
        pooled_sd([0.2], [0.2, 0.3])


def test_a_short_run_prints_one_row_per_preset_and_terrain(capsys) -> None:
    assert experiment(['field-plan', '--presets', 'constant,style5_field', '--terrains', 'mild',
                       '--seeds', '2', '--duration', '4']) == 0
    out = capsys.readouterr().out
    rows = [r for r in out.splitlines() if r.startswith('| constant |') or r.startswith('| style5')]
    assert len(rows) == 2
    # the constant preset is the 0 A arm itself: no change, never detectable
    assert '+0.0 mm' in rows[0] and 'never (no change)' in rows[0] and rows[0].endswith('| no |')


@pytest.mark.parametrize(('args', 'match'), [
    (['--seeds', '1'], r'--seeds 1: allowed an integer >= 2'),
    (['--terrains', 'bumpy'], r'--terrains: unknown bumpy; allowed mild, medium, aggressive'),
    (['--presets', 'nosuch'], r'controller_nosuch.yaml'),
    (['--spread', '-3'], r'--spread -3: allowed a value > 0 mm'),
    (['--power', '0.01'], r'--power 0.01: allowed \(0.05, 1\)'),
    (['--baseline-current', '3'], r'--baseline-current 3: allowed \[0, 2\] A'),
    (['--machine', 'nosuch'], r"unknown machine 'nosuch'"),
])
def test_bad_input_is_refused_in_one_line(args: list[str], match: str, capsys) -> None:
    assert experiment(['field-plan', *args]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert err.startswith('experiment field-plan: ')
    assert re.search(match, err), err


def test_each_plant_gets_its_table_and_the_plan_is_sized_for_the_worst(capsys) -> None:
    k40 = 'docs/model_structure/machine_k40.yaml'
    assert experiment(['field-plan', '--presets', 'estimated', '--terrains', 'mild', '--seeds', '2',
                       '--duration', '4', '--machine', f'30m,{k40}']) == 0
    out = capsys.readouterr().out
    assert out.count('| estimated | mild |') == 3  # one per plant, one over both
    assert f'over the 2 plants (30m, {k40}), N = 4' in out


def test_the_estimated_preset_takes_each_plants_constants() -> None:
    from boom_roll_study.experiments.field_plan import for_plant, preset_params
    p = preset_params('estimated')
    assert for_plant('estimated', p, 'docs/model_structure/machine_k40.yaml'
                     ).estimator_centering_stiffness == 1e6
    assert for_plant('estimated', p, '36m').estimator_boom_inertia != p.estimator_boom_inertia
    assert for_plant('style5_field', p, '36m') is p


def test_over_the_plants_the_most_passes_and_the_least_power() -> None:
    from boom_roll_study.experiments.field_plan import over_plants
    a = make_plan([0.23, 0.24, 0.25], [0.20, 0.21, 0.22], None, 4, 0.05, 0.8)
    b = make_plan([0.23, 0.24, 0.25], [0.225, 0.235, 0.245], None, 4, 0.05, 0.8)
    (row,) = over_plants({'p1': [('estimated', 'mild', a)], 'p2': [('estimated', 'mild', b)]})
    assert row[3] == str(max(a.needed, b.needed)) and row[4] == f'{100 * b.power_at_n:.0f} %'
    assert row[2] == f'{100 * a.change / a.baseline_mean:+.1f} to {100 * b.change / b.baseline_mean:+.1f} %'
    assert row[5] == 'no'
