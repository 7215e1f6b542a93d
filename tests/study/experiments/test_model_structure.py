"""The model diagnosis' measurements on signals of known shape: a linear decay's frequency and
damping ratio, a friction decay's constant step, a settling time's damping ratio, a harmonic's
gain and phase; bad input refused in one line."""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

from boom_roll_study.experiments.model_structure import fit_decay, harmonic, main, zeta_for_settling


def _decay(f: float, zeta: float, t: np.ndarray) -> np.ndarray:
    wn = 2 * math.pi * f / math.sqrt(1 - zeta ** 2)
    return 2.0 * np.exp(-zeta * wn * t) * np.cos(2 * math.pi * f * t) + 0.3  # rests at 0.3


def test_a_linear_decay_gives_its_frequency_and_damping_ratio() -> None:
    t = np.arange(0.0, 30.0, 0.01)
    d = fit_decay(t, _decay(0.5, 0.05, t), 0.0, floor=1e-3, from_rest=True)
    assert d.frequency == pytest.approx(0.5, rel=0.01)
    assert d.zeta == pytest.approx(0.05, rel=0.03)
    assert d.amplitudes[0] == pytest.approx(2.0, rel=0.01)


def test_a_friction_decay_loses_the_same_amplitude_every_half_cycle() -> None:
    t = np.arange(0.0, 6.0, 0.01)
    # Coulomb: the amplitude drops by 0.2 every half period (at the zero crossings) until it sticks
    amp = np.maximum(1.0 - 0.2 * np.floor((t + 0.25) / 0.5), 0.0)
    x = amp * np.cos(2 * math.pi * t)
    d = fit_decay(t, x, 0.0, floor=1e-3, from_rest=True)
    assert d.coulomb_step == pytest.approx(0.2, abs=0.01)
    assert d.frequency == pytest.approx(1.0, rel=0.02)


def test_the_settling_zeta_brings_the_envelope_to_a_tenth_in_the_time() -> None:
    for f, ts in ((0.14, 3.5), (0.5, 4.0), (1.0, 3.0)):
        z = zeta_for_settling(f, ts)
        wn = 2 * math.pi * f / math.sqrt(1 - z ** 2)
        assert math.exp(-z * wn * ts) == pytest.approx(0.1, rel=1e-9)


def test_harmonic_gain_and_phase() -> None:
    t = np.arange(0.0, 40.0, 0.01)
    u = np.sin(2 * math.pi * 0.25 * t)
    y = 1.6 * np.sin(2 * math.pi * 0.25 * t + math.radians(30)) + 0.1 * np.sin(2 * math.pi * 2 * t)
    gain, phase = harmonic(t, y, u, 0.25)
    assert gain == pytest.approx(1.6, rel=1e-3)
    assert phase == pytest.approx(30.0, abs=0.1)


@pytest.mark.parametrize(('args', 'match'), [
    (['decay', 'nosuch'], r"unknown machine 'nosuch'"),
    (['factors'], r'factors: give at least one machine file'),
    (['design', '--seeds', '0'], r'--seeds 0: allowed an integer >= 1'),
])
def test_bad_input_is_refused_in_one_line(args: list[str], match: str, capsys) -> None:
    assert main(args) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and err.startswith('model_structure: ')
    assert re.search(match, err), err


def test_factors_every_row_shows_every_figure_and_the_rows_met(monkeypatch) -> None:
    from boom_roll_sim.identify import FIGURES
    from boom_roll_study.experiments import model_structure

    def fake(machine, seeds):
        out = {f.key: f.field for f in FIGURES}  # the field itself: every value row met
        out['terrain_chassis_rate_mild'] = 0.5
        if machine.centering_preload > 0.0:
            out['terrain_boom_rate_medium'] = 0.42 * 2  # one row off
        return out

    monkeypatch.setattr(model_structure, 'figures', fake)
    table = model_structure.factors_table(['30m', 'docs/model_structure/machine_preload3.yaml'], 1,
                                       every_row=True)
    lines = table.splitlines()
    assert len(lines) == 2 + len(FIGURES) + 2
    assert any(line.startswith('| terrain medium, height control off: StDev boom roll rate | 0.42 deg/s | 0.42 | 0.84 |')
               for line in lines)
    # the field's own values meet every row of the card, one figure off costs one row
    met = [line for line in lines if 'card rows met' in line][0]
    assert met.split('|')[3:5] == [' **19** ', ' **18** ']
