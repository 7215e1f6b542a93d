"""boom_roll_sim.identify: the search machinery (bounds, cache/resume, writing the machine
file) on a stand-in for the simulator, so it runs in a second."""
from __future__ import annotations

import json
import shutil

import pytest

from boom_roll_sim import identify
from boom_roll_sim.machine import config_dir, load_machine


def _fake_figures(machine, seeds=(0,), terrain_duration=None):
    """Figures equal to the field's when the yield fraction at 0 A is 0.3 and r_d 1.0 m."""
    d = (machine.mr_yield_fraction_0A - 0.3) ** 2 + (machine.damper_lever_arm - 1.0) ** 2
    out = {f.key: f.field * (1.0 + d) for f in identify.FIGURES}
    out['terrain_chassis_rate_mild'] = 0.5
    return out


@pytest.mark.parametrize('fr', identify.FREE)
def test_free_parameter_unit_round_trip(fr):
    for v in (fr.lo, fr.hi, 0.5 * (fr.lo + fr.hi)):
        assert fr.from_unit(fr.to_unit(v)) == pytest.approx(v)
    assert fr.from_unit(-1.0) == pytest.approx(fr.lo) and fr.from_unit(2.0) == pytest.approx(fr.hi)


def test_objective_is_zero_at_the_field_and_grows():
    field = _fake_figures(load_machine('30m').replace(mr_yield_fraction_0A=0.3, damper_lever_arm=1.0))
    assert identify.objective(field) == pytest.approx(0.0, abs=1e-12)
    off = dict(field, wing_roll_0A=0.53 * 2)
    assert identify.objective(off) > identify.objective(field)
    assert identify.objective(off, exclude=('wing_roll_0A',)) == pytest.approx(0.0, abs=1e-12)


def test_weights_scale_their_figure_groups_only():
    field = _fake_figures(load_machine('30m').replace(mr_yield_fraction_0A=0.3, damper_lever_arm=1.0))
    off = dict(field, wing_roll_0A=0.53 * 2, terrain_boom_rate_medium=0.42 * 2)
    one = identify.objective(dict(field, wing_roll_0A=0.53 * 2))
    both = identify.objective(off)
    assert identify.objective(off, weights={'terrain': 3.0}) == pytest.approx(both + 2.0 * (both - one))
    assert identify.objective(off, weights={'wing': 0.0}) == pytest.approx(both - one)
    assert identify.objective(off, weights={'wing_roll_0A': 2.0, 'wing': 0.5}) == pytest.approx(both)


@pytest.mark.parametrize('item, message', [
    ('chassis=2', r"--weight 'chassis=2': unknown figure group 'chassis'; known: terrain, wing or a figure key"),
    ('terrain=-1', r"--weight 'terrain=-1': allowed GROUP=W with W a finite number >= 0"),
    ('terrain', r"--weight 'terrain': allowed GROUP=W"),
    ('wing=x', r"--weight 'wing=x': allowed GROUP=W")])
def test_bad_weight_names_the_option_and_the_rule(item, message):
    with pytest.raises(ValueError, match=message):
        identify.parse_weight(item)
    assert identify.parse_weight('terrain=2.5') == ('terrain', 2.5)


def test_identify_finds_the_point_resumes_from_cache_and_writes(tmp_path, monkeypatch):
    monkeypatch.setattr(identify, 'figures', _fake_figures)
    cache_path = tmp_path / 'cache.json'
    free = [f for f in identify.FREE if f.name in ('mr_yield_fraction_0A', 'damper_lever_arm')]
    base = load_machine('30m')
    best = identify.identify(base, free, identify.Cache(cache_path), n_lhs=8, n_nm=40, seed=0,
                             seeds=(0,), terrain_duration=None, log=lambda s: None)
    assert best['values']['mr_yield_fraction_0A'] == pytest.approx(0.3, abs=0.05)
    assert best['values']['damper_lever_arm'] == pytest.approx(1.0, abs=0.05)
    n = len(json.loads(cache_path.read_text())['rows'])
    # resumed: the same run again evaluates nothing new
    calls = []
    monkeypatch.setattr(identify, 'figures', lambda *a, **k: calls.append(1) or _fake_figures(*a, **k))
    identify.identify(base, free, identify.Cache(cache_path), n_lhs=8, n_nm=0, seed=0,
                      seeds=(0,), terrain_duration=None, log=lambda s: None)
    assert calls == [] and len(json.loads(cache_path.read_text())['rows']) == n
    # written into a copy of the machine file, source 'identified'
    path = tmp_path / 'machine_30m.yaml'
    shutil.copy(config_dir() / 'machine_30m.yaml', path)
    identify.write_machine(path, best['values'], 'test')
    m = load_machine(path)
    assert m.mr_yield_fraction_0A == pytest.approx(best['values']['mr_yield_fraction_0A'], rel=1e-3)
    assert "source: identified (test)" in path.read_text()
