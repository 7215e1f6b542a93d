"""The shared suspension physics: float and array forms agree, the exact increment updates
solve the continuous laws, the stops and the torque sum act as documented."""
from __future__ import annotations

import math

import numpy as np
import pytest

from boom_roll_common.damper import CURRENT_TABLE_A, RATE_TABLE_NS_M
from boom_roll_common.suspension import ARRAY, SCALAR, table_rate_array, table_rate_scalar

CURRENTS = np.linspace(-0.5, 2.5, 61)


def test_table_rate_float_and_array_agree_and_clamp() -> None:
    scalar = np.array([table_rate_scalar(float(i)) for i in CURRENTS])
    np.testing.assert_allclose(scalar, table_rate_array(CURRENTS), rtol=1e-14)
    assert [table_rate_scalar(i) for i in CURRENT_TABLE_A] == list(RATE_TABLE_NS_M)
    assert table_rate_scalar(-1.0) == RATE_TABLE_NS_M[0] and table_rate_scalar(3.0) == RATE_TABLE_NS_M[-1]


@pytest.mark.parametrize('name,args', [
    ('hysteretic_rate', (0.03, 40.0, 0.2, 1.5, 1 / 150)),
    ('bouc_wen_rate', (-0.02, 0.4, 1 / 0.002, 1 / 150)),
    ('bouc_wen_step', (0.3, -0.001, 0.002)),
    ('lugre_g', (0.004, 300.0, 150.0, 1 / 0.005)),
    ('lugre_step', (1e-4, 2e-4, 350.0, 1e6)),
    ('coulomb', (0.01, 300.0, 1 / 0.02)),
    ('stop_penetration', (0.05, 0.0436)),
    ('stop_torque', (0.01, -0.2, 1e6, 1e4)),
    ('coil_step', (0.2, 1.5, 0.8)),
])
def test_float_and_array_forms_agree(name: str, args: tuple[float, ...]) -> None:
    one = getattr(SCALAR, name)(*args)
    many = getattr(ARRAY, name)(*(np.full(3, a) for a in args))
    np.testing.assert_allclose(many, one, rtol=1e-14)
    assert isinstance(one, float)


def test_bouc_wen_step_is_the_exact_solution_of_the_rate() -> None:
    # at unit velocity the rate is dw/dx: integrate it finely over the stroke
    delta, w, dx = 0.002, -0.4, 0.003
    n = 20000
    w_num = w
    for _ in range(n):
        w_num += (dx / n) * SCALAR.bouc_wen_rate(1.0, w_num, 1 / delta, 0.0)
    assert SCALAR.bouc_wen_step(w, dx, delta) == pytest.approx(w_num, abs=1e-4)
    assert SCALAR.bouc_wen_step(w, 0.0, delta) == w
    assert SCALAR.bouc_wen_step(w, 1.0, delta) == pytest.approx(1.0)  # steady sliding: sign v


def test_lugre_step_is_the_exact_solution_of_the_rate_at_held_g() -> None:
    g, s0, z, dphi = 300.0, 1e6, -2e-4, 5e-4
    n = 20000
    z_num = z
    for _ in range(n):
        z_num += (dphi / n) * SCALAR.lugre_rate(1.0, z_num, g, s0, 0.0)
    assert SCALAR.lugre_step(z, dphi, g, s0) == pytest.approx(z_num, rel=1e-3)
    assert SCALAR.lugre_step(z, 1.0, g, s0) == pytest.approx(g / s0)  # sliding: z = g / sigma0


def test_lugre_stribeck_curve_falls_from_breakaway_to_coulomb() -> None:
    tc, ts, vs = 200.0, 350.0, 0.005
    assert SCALAR.lugre_g(0.0, tc, ts - tc, 1 / vs) == ts
    assert SCALAR.lugre_g(vs, tc, ts - tc, 1 / vs) == pytest.approx(tc + (ts - tc) / math.e)
    assert SCALAR.lugre_g(1.0, tc, ts - tc, 1 / vs) == pytest.approx(tc)


def test_coil_step_is_the_exact_lag() -> None:
    tau, h, i0, cmd = 0.03, 0.01, 0.2, 1.5
    i = i0
    n = 10000
    for _ in range(n):
        i += (h / n) * SCALAR.coil_rate(i, cmd, 1 / tau)
    assert SCALAR.coil_step(i0, cmd, math.exp(-h / tau)) == pytest.approx(i, rel=1e-4)
    assert SCALAR.coil_step(i0, cmd, 0.0) == cmd


def test_yield_split_keeps_the_table_rate_at_the_reference_velocity() -> None:
    v_ref = 0.075
    for i in (0.0, 0.7, 2.0):
        c = table_rate_scalar(i)
        f_y, c0 = SCALAR.yield_split(c, i, 0.4, 0.2, v_ref)
        assert SCALAR.mr_force(f_y, 1.0, c0, v_ref) / v_ref == pytest.approx(c)
        assert f_y == pytest.approx((0.4 + 0.2 * i) * c * v_ref)


def test_stops_act_only_beyond_the_angle_and_damp_only_in_contact() -> None:
    stop = 0.04
    assert SCALAR.stop_penetration(0.03, stop) == 0.0 == SCALAR.stop_penetration(-0.03, stop)
    assert SCALAR.stop_penetration(0.05, stop) == pytest.approx(0.01)
    assert SCALAR.stop_penetration(-0.05, stop) == pytest.approx(-0.01)
    assert SCALAR.stop_torque(0.0, 1.0, 1e6, 1e4) == 0.0
    assert SCALAR.stop_torque(0.01, 1.0, 1e6, 1e4) == pytest.approx(-1e4 - 1e4)


def test_suspension_torque_opposes_every_displacement_and_rate() -> None:
    # k_c, c_s, r_d, k_stop, c_stop
    k = (1e4, 2e3, 0.5, 1e6, 1e4)
    assert SCALAR.suspension_torque(0.01, 0.0, 0.0, 0.0, 0.0, *k) == pytest.approx(-100.0)
    assert SCALAR.suspension_torque(0.0, 0.1, 0.0, 0.0, 0.0, *k) == pytest.approx(-200.0)
    assert SCALAR.suspension_torque(0.0, 0.0, 1000.0, 30.0, 0.0, *k) == pytest.approx(-530.0)
    assert SCALAR.suspension_torque(0.05, 0.1, 0.0, 0.0, 0.01, *k) == pytest.approx(
        -500.0 - 200.0 - 1e4 - 1e3)
