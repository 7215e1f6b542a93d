"""The ground under the whole boom (docs/terrain.md): the 2D isotropic ISO 8608 surface, its
PSD class and lateral coherence, determinism per seed, the ground under each sensor in the
simulation, the level ground of the ramp, drive files with and without a ground file."""
from __future__ import annotations

import math

import numpy as np
import pytest

from boom_roll_sim import terrain
from boom_roll_sim.errors import ScenarioError
from boom_roll_sim.machine import load_machine
from boom_roll_sim.scenarios import load_scenario
from boom_roll_sim.simulation import Simulation

M30 = load_machine('30m')
DX = 0.05
N_PTS = 1 << 16  # a power of two: the periodogram of the whole line is exactly its spectrum
LENGTH = (N_PTS - 1) * DX


def _spectra(lines: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    assert lines.shape[1] == N_PTS
    return np.fft.rfftfreq(N_PTS, DX), np.fft.rfft(lines, axis=1)


def _band(n: np.ndarray, lo: float, hi: float) -> np.ndarray:
    return (n >= lo) & (n < hi)


@pytest.fixture(scope='module')
def medium_lines() -> list[np.ndarray]:
    """Class E (4096e-6 m^3) lines at the tracks and the 30 m machine's sensors, 12 seeds."""
    lateral = (1.5, -1.5) + M30.sensor_positions
    return [terrain.surface_lines(LENGTH, DX, 4096e-6, lateral, np.random.default_rng(s))
            for s in range(12)]


@pytest.mark.parametrize('gd0,lo,hi', [(4096e-6, 2048e-6, 8192e-6),  # class E (medium)
                                       (512e-6, 512e-6 / 1.25, 512e-6 * 1.25)])  # C/D (mild)
def test_every_line_has_the_iso8608_psd_of_its_class(gd0, lo, hi):
    # lines 1 km apart: independent realisations of the same surface (for the statistics)
    lines = terrain.surface_lines(LENGTH, DX, gd0, tuple(1000.0 * i for i in range(8)),
                                  np.random.default_rng(1))
    n, X = _spectra(lines)
    G = 2.0 * np.abs(X) ** 2 * DX / N_PTS  # one-sided periodogram, m^3
    edges = np.geomspace(0.01, 10.0, 13)
    for a, b in zip(edges[:-1], edges[1:]):
        sel = _band(n, a, b)
        ratio = G[:, sel].mean() / terrain.iso8608_psd(n[sel], gd0).mean()
        assert 0.8 < ratio < 1.25, (a, b, ratio)
    # fitted Gd(n0) and waviness on the band means: the class, and w = 2; a band's mean
    # of n^-2 is that of its point nc = mean(n^-2)^(-1/2)
    nc, gb = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        sel = _band(n, a, b)
        nc.append(np.mean(n[sel] ** -2.0) ** -0.5)
        gb.append(G[:, sel].mean())
    slope, icpt = np.polyfit(np.log10(np.array(nc) / terrain.N0), np.log10(gb), 1)
    gd_n0 = 10 ** icpt
    assert slope == pytest.approx(-2.0, abs=0.05)
    assert lo <= gd_n0 < hi and gd_n0 == pytest.approx(gd0, rel=0.15)
    assert np.allclose(G[:, _band(n, 10.5, 1e9)], 0.0, atol=1e-20)  # nothing outside the band


@pytest.mark.parametrize('i,j,distance', [(0, 1, 3.0),     # left and right wheel track
                                          (0, 2, 11.0),    # left track and L2
                                          (1, 5, 11.0),    # right track and R2
                                          (0, 5, 14.0),    # left track and R2
                                          (2, 3, 5.5)])    # L2 and L1
def test_lines_are_coherent_at_long_wavelengths_only(medium_lines, i, j, distance):
    spectra = [_spectra(lines) for lines in medium_lines]
    n = spectra[0][0]

    def coherence(lo: float, hi: float) -> float:
        """Estimated cross-spectrum / auto-spectrum over the band and the realisations."""
        s = _band(n, lo, hi)
        cross = sum(np.sum(X[i, s] * np.conj(X[j, s])) for _, X in spectra)
        auto = [sum(np.sum(np.abs(X[k, s]) ** 2) for _, X in spectra) for k in (i, j)]
        return float(cross.real / math.sqrt(auto[0] * auto[1]))

    for lo, hi in ((0.01, 0.02), (0.02, 0.04), (0.04, 0.08), (0.08, 0.16), (0.16, 0.32)):
        s = _band(n, lo, hi)
        want = float(np.mean(terrain.isotropic_coherence(n[s], distance)))
        assert coherence(lo, hi) == pytest.approx(want, abs=0.1), (lo, hi)
    # the longest waves move the whole width together, the short ones are independent
    assert coherence(0.01, 0.02) > (0.85 if distance <= 3.0 else 0.3)
    assert abs(coherence(0.5, 10.0)) < 0.03


def test_isotropic_coherence_closed_form():
    # w = 2: rho = nu K1(nu), nu = 2 pi n B; rho -> 1 - nu^2/2 ln(2/nu) ... at small nu
    from scipy.special import k1
    n = np.array([0.001, 0.01, 0.05, 0.2, 1.0])
    nu = 2 * math.pi * n * 3.0
    assert np.allclose(terrain.isotropic_coherence(n, 3.0), nu * k1(nu))
    assert np.all(np.diff(terrain.isotropic_coherence(n, 3.0)) < 0)
    assert terrain.isotropic_coherence(np.array([0.0]), 3.0)[0] == 1.0
    assert np.all(terrain.isotropic_coherence(n, 0.0) == 1.0)


def test_same_seed_same_ground_other_seed_other_ground():
    s = load_scenario('terrain_medium', M30)
    t = np.arange(0.0, 60.0, 0.05)
    a = np.column_stack(s.wheel_ground(t, 3) + (s.sensor_ground(t, 3),))
    b = np.column_stack(s.wheel_ground(t, 3) + (s.sensor_ground(t, 3),))
    c = np.column_stack(s.wheel_ground(t, 4) + (s.sensor_ground(t, 4),))
    assert np.array_equal(a, b) and not np.allclose(a, c)
    lat = (1.5, -1.5) + M30.sensor_positions
    g1 = terrain.surface_lines(100.0, DX, 1e-3, lat, np.random.default_rng(9))
    g2 = terrain.surface_lines(100.0, DX, 1e-3, lat, np.random.default_rng(9))
    assert np.array_equal(g1, g2)


def test_a_case_sees_the_same_ground_alone_and_in_a_batch():
    s = load_scenario('terrain_medium', M30)
    alone = Simulation(M30, s, seed=2)
    batch = Simulation(M30, [s, s, s], seed=[0, 2, 1], n_cases=3)
    for t in (0.5, 1.0, 25.0):
        alone.advance(t, 0.0)
        batch.advance(t, 0.0)
        assert np.allclose(alone.truth().heights, batch.truth().heights[1], atol=1e-9)


def test_sensors_read_the_ground_under_them():
    """Truth heights = sensor point height - drop - the scenario's ground under that sensor;
    the wheels ride on the first two lines of the same surface."""
    s = load_scenario('terrain_medium', M30)
    assert s.boom_ground == 'surface'
    sim = Simulation(M30, [s, s], seed=[0, 1], n_cases=2)
    sim.advance(12.34, 0.0)
    y, z = sim.plant.boom_points(sim.state(), np.asarray(M30.sensor_positions))
    ground = np.stack([s.sensor_ground(np.array([12.34]), sd)[0] for sd in (0, 1)])
    assert np.allclose(sim.truth().heights, z - sim._sensor_drop - ground, atol=1e-12)
    zl = np.array([s.wheel_ground(np.array([12.34]), sd)[0][0] for sd in (0, 1)])
    assert np.allclose(sim.truth().ground_left_wheel, zl, atol=1e-12)
    # the ground under R2 is its own profile, not the plane through the tracks
    t = np.arange(0.0, 60.0, 0.1)
    zl, zr = s.wheel_ground(t, 0)
    plane = 0.5 * (zl + zr) + (zl - zr) / M30.track_width * M30.sensor_positions[3]
    under = s.sensor_ground(t, 0)[:, 3]
    assert np.std(under - plane) > 0.02
    assert 0.0 < np.corrcoef(under, 0.5 * (zl + zr))[0, 1] < 0.9  # long waves shared


def test_sensor_lines_sit_behind_the_rear_axle():
    s = load_scenario('terrain_medium', M30)
    lines, x0, dx = __import__('boom_roll_sim.scenarios', fromlist=['_surface_lines'])._surface_lines(s, 0)
    t = np.array([10.0])
    x = s.speed * 10.0 - s.opt('boom_behind_axle') + x0
    got = s.sensor_ground(t, 0)[0]
    want = [np.interp(x, np.arange(lines.shape[1]) * dx, lines[2 + j]) for j in range(4)]
    assert np.allclose(got, want, atol=1e-12)


def test_waterway_crosses_the_whole_boom_at_its_angle(tmp_path):
    f = tmp_path / 'scenarios.yaml'
    base = '  kind: terrain\n  duration: 60\n  speed_kmh: 19.3\n  gd0: 4.096e-3\n'
    f.write_text(f'ww:\n{base}  waterway: {{distance: 150.0, width: 3.0, depth: 0.15, '
                 f'angle_deg: 45.0}}\nnw:\n{base}  realisation_of: ww\n')
    ww, nw = (load_scenario(n, M30, scenarios_file=f) for n in ('ww', 'nw'))
    t = np.arange(0.0, 60.0, 0.01)
    ditch = ww.sensor_ground(t, 0) - nw.sensor_ground(t, 0)  # same surface, one with the ditch
    assert ditch.min() == pytest.approx(-0.15, abs=0.002)
    x = ww.speed * t[np.argmin(ditch, axis=0)] - 2.0  # the sensor line, 2 m behind the axle
    # a line at y meets the 45 deg ditch (1.5 - y) m after the left track's 150 m; its
    # centre is half the 3 / cos 45 m along-x width further
    want = 150.0 + (1.5 - np.asarray(M30.sensor_positions)) + 1.5 * 2 ** 0.5
    assert np.allclose(x, want, atol=0.06)
    dl = np.array(ww.wheel_ground(t, 0)) - np.array(nw.wheel_ground(t, 0))
    assert -0.15 < dl.min() < -0.07  # the wheels too (two axles 4 m apart averaged)


def test_plane_variant_selects_the_old_model_with_the_old_tracks():
    from boom_roll_sim import scenarios as sc
    s = load_scenario('terrain_medium_plane', M30)
    assert s.boom_ground == 'plane' and s.opt('realisation_of') == 'terrain_medium'
    left, right, dx = sc._terrain_tracks(s, 1)
    h = sum(ord(c) * (i + 1) for i, c in enumerate('terrain_medium')) % (2 ** 31)
    length = s.speed * (s.duration + 120.0) + M30.wheelbase + 10.0
    L, R = terrain.iso8608_tracks(length, dx, 4096e-6, 3.0, 0.08, np.random.default_rng([1, h]))
    assert np.array_equal(left, L) and np.array_equal(right, R)
    with pytest.raises(ScenarioError, match="no ground under the sensors with boom_ground 'plane'"):
        s.sensor_ground(np.array([0.0]))


@pytest.mark.parametrize('body,match', [
    ('t:\n  kind: terrain\n  duration: 60\n  speed_kmh: 19.3\n  gd0: 1.0e-3\n  boom_ground: plane\n',
     r"scenarios.yaml: scenario 't' is missing field 'coherence_n' \(the two-track terrain of "
     r"boom_ground 'plane' needs it\)"),
    ('t:\n  kind: terrain\n  duration: 60\n  speed_kmh: 19.3\n  gd0: 1.0e-3\n  boom_behind_axle: -1\n',
     r"scenario 't' field 'boom_behind_axle' = -1 must be a number in \[0, 50\]"),
    ('t:\n  kind: terrain\n  duration: 60\n  speed_kmh: 19.3\n  gd0: 1.0e-3\n  realisation_of: 3\n',
     r"scenario 't' field 'realisation_of' = 3 must be a scenario name"),
    ('t:\n  kind: ramp\n  duration: 12\n  speed_kmh: 16\n  height: 0.45\n  slope_deg: 10\n  flat: 3\n'
     '  lead_in: 0\n  boom_ground: surface\n',
     r"scenario 't' field 'boom_ground' = 'surface' needs kind terrain"),
])
def test_malformed_terrain_definition(tmp_path, body, match):
    f = tmp_path / 'scenarios.yaml'
    f.write_text(body)
    with pytest.raises(ScenarioError, match=match):
        load_scenario('t', M30, scenarios_file=f)


def test_surface_is_the_default_ground_of_a_terrain(tmp_path):
    f = tmp_path / 'scenarios.yaml'
    f.write_text('t:\n  kind: terrain\n  duration: 60\n  speed_kmh: 19.3\n  gd0: 1.0e-3\n')
    s = load_scenario('t', M30, scenarios_file=f)
    assert s.boom_ground == 'surface' and s.opt('boom_behind_axle') == 2.0
    for name in ('terrain_mild', 'terrain_medium', 'terrain_aggressive'):
        assert load_scenario(name, M30).boom_ground == 'surface'


def test_ramp_keeps_level_ground_under_the_boom():
    s = load_scenario('ramp', M30)
    assert s.boom_ground == 'level'
    sim = Simulation(M30, s)
    wheel = []
    for t in (0.5, 1.0, 1.5, 2.0, 3.0):  # on the ramp: the chassis rolls, the ground under the
        sim.advance(t, 0.0)               # boom stays 0
        tr = sim.truth()
        _, z = sim.plant.boom_points(sim.state(), np.asarray(M30.sensor_positions))
        assert np.allclose(tr.heights, z[0] - sim._sensor_drop, atol=1e-12)
        wheel.append(tr.ground_left_wheel)
    assert max(wheel) > 0.2  # the left wheels were on the ramp


def _drive(tmp_path, n=80):
    f = tmp_path / 'drive.csv'
    f.write_text('t,chassis_roll_deg\n' + ''.join(f'{10 + 0.1 * i:.1f},{math.sin(0.3 * i):.4f}\n'
                                                  for i in range(n)))
    return f


def test_drive_file_alone_keeps_level_ground(tmp_path):
    s = load_scenario(f'drive_file:{_drive(tmp_path)}', M30)
    assert s.boom_ground == 'level' and s.ground_profile is None


def test_drive_file_with_ground_file_reads_the_ground_under_each_sensor(tmp_path):
    drive = _drive(tmp_path)
    g = tmp_path / 'ground.csv'
    # the drive file's clock (it starts at 10 s); a column the machine does not have is ignored
    g.write_text('# ground under the sensors, m\nt,R2,R1,L1,L2,note\n'
                 '9.0,0.0,0.0,0.0,0.0,x\n12.0,-0.2,0.1,0.0,0.05,y\n20.0,-0.2,0.1,0.0,0.05,z\n')
    s = load_scenario(f'drive_file:{drive},ground_file:{g}', M30)
    assert s.boom_ground == 'surface'
    # machine order L2 L1 R1 R2; t = 0 is the drive file's first sample (10 s)
    got = s.sensor_ground(np.array([-1.0, 0.5, 2.0, 5.0]))
    assert np.allclose(got[1], np.array([0.05, 0.0, 0.1, -0.2]) * 1.5 / 3.0)
    assert np.allclose(got[2:], [[0.05, 0.0, 0.1, -0.2]] * 2) and np.allclose(got[0], 0.0)
    level = Simulation(M30, load_scenario(f'drive_file:{drive}', M30))
    ground = Simulation(M30, s)
    level.advance(5.0, 0.0)
    ground.advance(5.0, 0.0)
    # the same plant motion (the ground under the sensors is not a plant input) ...
    assert np.allclose(level.state(), ground.state(), atol=1e-12)
    # ... and the heights above the ground under each sensor
    assert np.allclose(level.truth().heights - ground.truth().heights, [0.05, 0.0, 0.1, -0.2],
                       atol=1e-12)


@pytest.mark.parametrize('text,match', [
    (None, r'ground file .*ground.csv: cannot read'),
    ('', r'ground file .*ground.csv: empty'),
    ('time,L2,L1,R1,R2\n', r"ground file .*ground.csv, line 1: no field 't' in header"),
    ('t,L2,L1,R1\n10,0,0,0\n', r"ground file .*ground.csv, line 1: no field 'R2' in header "
     r".*\(want t and one column per sensor: L2, L1, R1, R2\)"),
    ('t,L2,L1,R1,R2\n10,0,0,0,0\n11,0,0,abc,0\n',
     r"ground file .*ground.csv, line 3: field 'R1' = 'abc' is not a number"),
    ('t,L2,L1,R1,R2\n10,0,0,0,0\n11,0,0,0\n',
     r"ground file .*ground.csv, line 3: field 'R2' = '<missing>' is not a number"),
    ('t,L2,L1,R1,R2\n10,0,0,0,0\n11,0,nan,0,0\n',
     r"ground file .*ground.csv, line 3: field 'L1' = nan is not finite"),
    ('t,L2,L1,R1,R2\n10,0,0,0,0\n11,7,0,0,0\n',
     r"ground file .*ground.csv, line 3: field 'L2' = 7.0 outside \+-5 m"),
    ('t,L2,L1,R1,R2\n10,0,0,0,0\n10,0,0,0,0\n',
     r"ground file .*ground.csv, line 3: field 't' = 10.0 does not increase"),
    ('t,L2,L1,R1,R2\n10,0,0,0,0\n', r'ground file .*ground.csv: needs at least two data lines'),
    ('t,L2,L1,R1,R2\n10.5,0,0,0,0\n30,0,0,0,0\n',
     r"ground file .*ground.csv: field 't' covers 10.5 to 30 s, the drive file 10 to 17.9 s"),
])
def test_malformed_ground_file(tmp_path, text, match):
    drive = _drive(tmp_path)
    g = tmp_path / 'ground.csv'
    if text is not None:
        g.write_text(text)
    with pytest.raises(ScenarioError, match=match):
        load_scenario(f'drive_file:{drive},ground_file:{g}', M30)


def test_a_broken_drive_file_is_reported_before_its_ground_file(tmp_path):
    d = tmp_path / 'drive.csv'
    d.write_text('t,roll\n0,1\n')
    with pytest.raises(ScenarioError, match=r"drive file .*drive.csv, line 1: no field 'chassis_roll'"):
        load_scenario(f'drive_file:{d},ground_file:{tmp_path / "none.csv"}', M30)


def test_sensor_ground_is_the_surface_under_each_sensor_at_sim_time():
    scenario = load_scenario('terrain_medium', M30)
    sim = Simulation(M30, [scenario] * 2, seed=[3, 4], n_cases=2)
    for t in (2.0, 2.5, 7.3):
        sim.advance(t, np.zeros(2))
        ground = sim.sensor_ground()
        assert ground.shape == (2, M30.n_sensors)
        for case, seed in enumerate((3, 4)):
            expected = scenario.sensor_ground(np.array([sim.t]), seed)[0]
            np.testing.assert_allclose(ground[case], expected, rtol=0, atol=1e-12)
        assert not np.allclose(ground[0], ground[1])  # each case its own seed's surface
    assert np.ptp(ground[0]) > 1e-3  # the surface differs across the boom, not one line
