"""The boom suspension's physics, one definition for the plant, the estimator and the compiled
plant: MR damper (table rate, yield split, force, Bouc-Wen state), LuGre friction, roll stops,
coil lag and the suspension torque on the boom (docs/model.md).

Every function is plain arithmetic plus the elementwise functions of one `Ops`; `physics(ops)`
binds them to it, so the same definitions run on Python floats (`SCALAR`, no numpy call
overhead), on numpy arrays (`ARRAY`) and, compiled by numba with scalar ops, inside a loop
over cases (boom_roll_sim.compiled_plant). Units: SI; relative roll rad, damper stroke m.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from .damper import CURRENT_TABLE_A, RATE_TABLE_NS_M

Fn = Callable[..., Any]

_TABLE_I = tuple(float(x) for x in CURRENT_TABLE_A)
_TABLE_C = tuple(float(x) for x in RATE_TABLE_NS_M)
_TI, _TC = np.asarray(_TABLE_I), np.asarray(_TABLE_C)
_TLAST = len(_TABLE_I) - 1


def table_rate_scalar(i: float) -> float:
    """N*s/m, the MR table rate at coil current i (A), piecewise linear, clamped."""
    if i <= _TABLE_I[0]:
        return _TABLE_C[0]
    if i >= _TABLE_I[_TLAST]:
        return _TABLE_C[_TLAST]
    k = 0
    while i >= _TABLE_I[k + 1]:
        k += 1
    i0, i1 = _TABLE_I[k], _TABLE_I[k + 1]
    return _TABLE_C[k] + (_TABLE_C[k + 1] - _TABLE_C[k]) * (i - i0) / (i1 - i0)


def table_rate_array(i: Any) -> Any:
    """N*s/m, the MR table rate at coil currents i (A), numpy's interpolation, clamped."""
    return np.interp(i, _TI, _TC)


def _pos(x: float) -> float:
    return x if x > 0.0 else 0.0


def _neg(x: float) -> float:
    return x if x < 0.0 else 0.0


def _sign(x: float) -> float:
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


def _array_pos(x: Any) -> Any:
    return np.maximum(x, 0.0)


def _array_neg(x: Any) -> Any:
    return np.minimum(x, 0.0)


class Ops(NamedTuple):
    """The elementwise functions the physics needs (floats or numpy)."""

    sin: Fn
    cos: Fn
    pos: Fn  # max(x, 0)
    neg: Fn  # min(x, 0)
    tanh: Fn
    abs: Fn
    exp: Fn
    sign: Fn
    table_rate: Fn  # the MR table: coil current (A) -> equivalent rate (N*s/m)


SCALAR_OPS = Ops(math.sin, math.cos, _pos, _neg, math.tanh, abs, math.exp, _sign, table_rate_scalar)
ARRAY_OPS = Ops(np.sin, np.cos, _array_pos, _array_neg, np.tanh, np.abs, np.exp, np.sign, table_rate_array)


class Physics(NamedTuple):
    """The suspension's functions bound to one Ops (see `physics`)."""

    hysteretic_rate: Fn
    bouc_wen_rate: Fn
    bouc_wen_step: Fn
    yield_split: Fn
    mr_force: Fn
    bingham_shape: Fn
    lugre_g: Fn
    lugre_rate: Fn
    lugre_step: Fn
    friction_torque: Fn
    lugre: Fn
    coulomb: Fn
    stop_penetration: Fn
    stop_torque: Fn
    coil_rate: Fn
    coil_step: Fn
    suspension_torque: Fn
    preload_torque: Fn


def _damper(o: Ops) -> dict[str, Fn]:
    pos, tanh, fabs, exp, sign = o.pos, o.tanh, o.abs, o.exp, o.sign

    def hysteretic_rate(v: Any, lam: Any, x: Any, gain: Any, inv_lmax: float) -> Any:
        """d/dt of a Dahl-type hysteretic state x: gain v - lam x (steady sliding x = gain v /
        lam), relaxing no faster than 1 / inv_lmax (the whole rate is scaled down above it)."""
        return (gain * v - lam * x) / (1.0 + pos(lam * inv_lmax - 1.0))

    def bouc_wen_rate(v: Any, w: Any, inv_delta: float, inv_lmax: float) -> Any:
        """dw/dt of the MR yield state at damper velocity v (m/s) (Bouc-Wen, n = 1, beta = 1,
        gamma = 0, i.e. Dahl): (v - |v| w) / delta; steady sliding w = sign v."""
        return hysteretic_rate(v, fabs(v) * inv_delta, w, inv_delta, inv_lmax)

    def bouc_wen_step(w: Any, dx: Any, delta: Any) -> Any:
        """The yield state after a damper stroke increment dx (m), exact for a monotone dx:
        rate-independent, it needs the displacement, not the velocity."""
        s = sign(dx)
        return s + (w - s) * exp(-fabs(dx) / delta)

    def yield_split(c_eq: Any, i: Any, f0: Any, dfi: Any, v_y: Any) -> tuple[Any, Any]:
        """(F_y N, c0 N*s/m): the table's equivalent rate c_eq at coil current i (A) split into a
        yield force and a viscous rate, yield fraction f0 + dfi i, F_y = f c_eq v_y (v_y: the
        reference velocity over the yield shape there)."""
        fy = f0 + dfi * i
        return fy * c_eq * v_y, c_eq - fy * c_eq

    def mr_force(f_y: Any, s: Any, c0: Any, v: Any) -> Any:
        """N, the damper set's force: yield force times its shape s (Bouc-Wen state or
        Bingham's tanh) plus the viscous part at damper velocity v (m/s)."""
        return f_y * s + c0 * v

    def bingham_shape(v: Any, inv_v0: Any) -> Any:
        """The Bingham yield shape tanh(v / v0) at damper velocity v (m/s)."""
        return tanh(v * inv_v0)

    return {'hysteretic_rate': hysteretic_rate, 'bouc_wen_rate': bouc_wen_rate,
            'bouc_wen_step': bouc_wen_step, 'yield_split': yield_split, 'mr_force': mr_force,
            'bingham_shape': bingham_shape}


def _friction(o: Ops, hysteretic_rate: Fn) -> dict[str, Fn]:
    tanh, fabs, exp, sign = o.tanh, o.abs, o.exp, o.sign

    def lugre_g(v: Any, tc: Any, dts: Any, inv_vs: Any) -> Any:
        """N*m, the Stribeck curve g(v) = Tc + (Ts - Tc) exp(-(v/vs)^2) at relative rate v."""
        return tc + dts * exp(-(v * inv_vs) * (v * inv_vs))

    def lugre_rate(v: Any, z: Any, g: Any, s0: Any, inv_lmax: float) -> Any:
        """dz/dt of the bristle state: v - s0 |v| z / g(v)."""
        return hysteretic_rate(v, s0 * fabs(v) / g, z, 1.0, inv_lmax)

    def lugre_step(z: Any, dphi: Any, g: Any, s0: Any) -> Any:
        """The bristle state after a relative roll increment dphi (rad), g(v) held, exact for
        a monotone dphi."""
        z_ss = sign(dphi) * g / s0
        return z_ss + (z - z_ss) * exp(-s0 * fabs(dphi) / g)

    def friction_torque(z: Any, dz: Any, s0: Any, s1: Any) -> Any:
        """N*m, LuGre: sigma0 z + sigma1 dz/dt."""
        return s0 * z + s1 * dz

    def lugre(v: Any, z: Any, tc: Any, dts: Any, inv_vs: Any, s0: Any, s1: Any,
              inv_lmax: float) -> tuple[Any, Any]:
        """LuGre friction (torque N*m, dz/dt) at relative rate v with bristle state z."""
        dz = lugre_rate(v, z, lugre_g(v, tc, dts, inv_vs), s0, inv_lmax)
        return friction_torque(z, dz, s0, s1), dz

    def coulomb(v: Any, tf: Any, inv_vf: Any) -> Any:
        """N*m, Coulomb friction tf smoothed over +-vf (a viscous damper of tf / vf below it),
        so that RK4 stays smooth."""
        return tf * tanh(v * inv_vf)

    return {'lugre_g': lugre_g, 'lugre_rate': lugre_rate, 'lugre_step': lugre_step,
            'friction_torque': friction_torque, 'lugre': lugre, 'coulomb': coulomb}


def _frame(o: Ops) -> dict[str, Fn]:
    pos, neg, tanh = o.pos, o.neg, o.tanh

    def stop_penetration(rel: Any, stop: Any) -> Any:
        """rad, how far the relative roll is beyond the roll stops at +-stop (0 between)."""
        return pos(rel - stop) + neg(rel + stop)

    def stop_torque(pen: Any, reld: Any, k_stop: Any, c_stop: Any) -> Any:
        """N*m on the boom from the stops: spring on the penetration, damper while in contact."""
        return -k_stop * pen - c_stop * reld * (pen != 0.0)

    def coil_rate(i: Any, i_cmd: Any, inv_tau: Any) -> Any:
        """A/s, the coil current's first-order lag towards the command."""
        return (i_cmd - i) * inv_tau

    def coil_step(i: Any, i_cmd: Any, decay: Any) -> Any:
        """A, the coil current after a step over which the command is held; decay =
        exp(-h / tau) (0: no lag)."""
        return i_cmd + (i - i_cmd) * decay

    def suspension_torque(rel: Any, reld: Any, f_mr: Any, t_f: Any, pen: Any, k_c: Any, c_s: Any,
                          r_d: Any, k_stop: Any, c_stop: Any) -> Any:
        """N*m on the boom from the chassis at relative roll rel (rad) and rate reld (rad/s):
        centring springs, dampers, MR force f_mr (N) at lever r_d (m), friction t_f, stops."""
        return (-k_c * rel - c_s * reld - r_d * f_mr - t_f
                - k_stop * pen - c_stop * reld * (pen != 0.0))

    def preload_torque(rel: Any, p: Any, inv_w: Any) -> Any:
        """N*m on the boom from preloaded centring springs at relative roll rel (rad): each
        spring sits in a cage at its preload p (N*m about P), so off centre the pair pushes
        back with at least p; -p tanh(rel / w), the cage's play w = 1 / inv_w (rad) smoothing
        the sign so that RK4 stays smooth. Conservative: potential p w ln cosh(rel / w)."""
        return -p * tanh(rel * inv_w)

    return {'stop_penetration': stop_penetration, 'stop_torque': stop_torque, 'coil_rate': coil_rate,
            'coil_step': coil_step, 'suspension_torque': suspension_torque,
            'preload_torque': preload_torque}


def physics(o: Ops) -> Physics:
    """The suspension's functions computing with the elementwise functions of `o`."""
    damper = _damper(o)
    return Physics(**damper, **_friction(o, damper['hysteretic_rate']), **_frame(o))


SCALAR = physics(SCALAR_OPS)
ARRAY = physics(ARRAY_OPS)
