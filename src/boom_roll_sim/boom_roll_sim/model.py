"""The plant: rear-view (roll-plane) rigid bodies, vectorised over cases.

Bodies: the chassis (heave z, roll phi about a roll axis O at axle height, on one lumped
spring/damper per side at +-track/2), the boom (absolute roll theta about the effective pivot
P of the twin-link suspension, P fixed on the chassis center frame at pivot_height above O),
and two wings hinged to the boom's center section whose fold angles follow their hydraulic
cylinders kinematically (the cylinder supplies whatever force the motion needs, so the
reaction torques on the boom are real). Equations: docs/model.md.

State (11 components, each a float for one case or an array (n,)):
    z, z_dot, phi, phi_dot, theta, theta_dot, c_mr, x_left, v_left, x_right, v_right
The same right-hand side runs on Python floats (one case: no numpy call overhead) and on
numpy arrays (a batch): only +-*/ and the `ops` functions are used.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from .machine import MachineParams

GRAVITY = 9.81  # m/s^2
STATE_NAMES = ('z', 'z_dot', 'phi', 'phi_dot', 'theta', 'theta_dot', 'c_mr',
               'x_left', 'v_left', 'x_right', 'v_right')
N_STATE = len(STATE_NAMES)
(IZ, IZD, IPHI, IPHID, ITH, ITHD, ICMR, IXL, IVL, IXR, IVR) = range(N_STATE)


@dataclass(frozen=True)
class Ops:
    """The elementwise functions the right-hand side needs (floats or numpy)."""

    sin: Callable[[Any], Any]
    cos: Callable[[Any], Any]
    pos: Callable[[Any], Any]  # max(x, 0)
    neg: Callable[[Any], Any]  # min(x, 0)
    tanh: Callable[[Any], Any]


SCALAR_OPS = Ops(math.sin, math.cos, lambda x: x if x > 0.0 else 0.0,
                 lambda x: x if x < 0.0 else 0.0, math.tanh)
ARRAY_OPS = Ops(np.sin, np.cos, lambda x: np.maximum(x, 0.0), lambda x: np.minimum(x, 0.0),
                np.tanh)


class Plant:
    """Right-hand side and RK4 step of the plant; see the module docstring for the state.

    `roll_stops=False` removes the stop contacts (the boom release check from beyond them)."""

    def __init__(self, m: MachineParams, scalar: bool, roll_stops: bool = True) -> None:
        self.m = m
        self.ops = SCALAR_OPS if scalar else ARRAY_OPS
        mw, l, yh, dh = m.wing_mass, m.wing_cg_from_hinge, m.hinge_lateral, m.hinge_below_pivot
        self.mb = m.boom_mass
        self.mwl = mw * l
        self.I0 = (m.center_inertia + m.center_mass * m.center_cg_below_pivot ** 2
                   + 2.0 * (mw * (yh * yh + dh * dh + l * l) + m.wing_inertia))
        self.sGz0 = (-m.center_mass * m.center_cg_below_pivot - 2.0 * mw * dh) / self.mb
        self.M11 = (m.chassis_roll_inertia + m.chassis_mass * m.chassis_cg_height ** 2
                    + self.mb * m.pivot_height ** 2)
        self.k_gravity = (m.chassis_mass * m.chassis_cg_height + self.mb * m.pivot_height) * GRAVITY
        self.roll_stiffness = 2.0 * m.wheel_stiffness * (m.track_width / 2) ** 2
        self.roll_damping = 2.0 * m.wheel_damping * (m.track_width / 2) ** 2
        self.inv_mtot = 1.0 / (m.chassis_mass + self.mb)
        self.inv_rc = 1.0 / m.cylinder_lever_arm
        self.inv_tau_cyl = 1.0 / m.cylinder_time_constant
        self.inv_tau_mr = 1.0 / max(m.mr_time_constant, 1e-3)
        self.k_stop = m.roll_stop_stiffness if roll_stops else 0.0
        self.c_stop = m.roll_stop_damping if roll_stops else 0.0
        self.rhs = self._make_rhs()

    def wing_angle(self, x: Any) -> Any:
        """rad, fold angle (positive raised) for cylinder extension x (m)."""
        return (x - self.m.cylinder_rest_extension) * self.inv_rc

    def _make_rhs(self) -> Callable[..., tuple[Any, ...]]:
        m, o = self.m, self.ops
        sin, cos, pos, neg, tanh = o.sin, o.cos, o.pos, o.neg, o.tanh
        mb, mwl, I0, sGz0, M11 = self.mb, self.mwl, self.I0, self.sGz0, self.M11
        mwl_mb, two_mwl = mwl / mb, 2.0 * mwl
        l, yh, dh, Jw = m.wing_cg_from_hinge, m.hinge_lateral, m.hinge_below_pivot, m.wing_inertia
        x0, inv_rc, inv_tc, inv_tmr = m.cylinder_rest_extension, self.inv_rc, self.inv_tau_cyl, self.inv_tau_mr
        a, kw, cw, inv_mtot = m.track_width / 2, m.wheel_stiffness, m.wheel_damping, self.inv_mtot
        hp, g = m.pivot_height, GRAVITY
        mbhp_mchc = mb * hp + m.chassis_mass * m.chassis_cg_height
        kc, cs_, rd2 = m.centering_stiffness, m.suspension_damping, m.damper_lever_arm ** 2
        stop, ks, cst = m.roll_stop_angle, self.k_stop, self.c_stop
        # Coulomb friction of the suspension, smoothed over +-friction_velocity so RK4 stays
        # smooth: below that relative rate it acts as a viscous damper of tf / vf.
        tf, inv_vf = m.suspension_friction, 1.0 / m.friction_velocity

        def rhs(z: Any, zd: Any, ph: Any, phd: Any, th: Any, thd: Any, cmr: Any,
                xL: Any, vL: Any, xR: Any, vR: Any,
                zgl: Any, zgr: Any, vgl: Any, vgr: Any,
                ccmd: Any, uL: Any, uR: Any) -> tuple[Any, ...]:
            # wings: angle, rate, acceleration from the cylinder (first-order velocity lag)
            bL = (xL - x0) * inv_rc
            bR = (xR - x0) * inv_rc
            aL = (uL - vL) * inv_tc
            aR = (uR - vR) * inv_tc
            bdL, bdR = vL * inv_rc, vR * inv_rc
            cL, sL, cR, sR = cos(bL), sin(bL), cos(bR), sin(bR)
            huL = yh * cL - dh * sL
            huR = yh * cR - dh * sR
            dhuL = -yh * sL - dh * cL
            dhuR = -yh * sR - dh * cR
            inertia = I0 + two_mwl * (huL + huR)
            inertia_dot = two_mwl * (dhuL * bdL + dhuR * bdR)
            wing_torque = ((mwl * (huL + l) + Jw) * (aL * inv_rc) + mwl * dhuL * bdL * bdL
                           - (mwl * (huR + l) + Jw) * (aR * inv_rc) - mwl * dhuR * bdR * bdR)
            # boom CG relative to P, absolute frame
            sGy = mwl_mb * (cL - cR)
            sGz = sGz0 + mwl_mb * (sL + sR)
            cth, sth, cph, sph = cos(th), sin(th), cos(ph), sin(ph)
            rGy = sGy * cth - sGz * sth
            rGz = sGy * sth + sGz * cth
            # chassis suspension
            FL = -kw * (z + a * sph - zgl) - cw * (zd + a * cph * phd - vgl)
            FR = -kw * (z - a * sph - zgr) - cw * (zd - a * cph * phd - vgr)
            zdd = (FL + FR) * inv_mtot
            # boom-chassis: centering springs, dampers, roll stops (act on both bodies)
            rel = th - ph
            reld = thd - phd
            pen = pos(rel - stop) + neg(rel + stop)
            tau = (-kc * rel - (cmr * rd2 + cs_) * reld - tf * tanh(reld * inv_vf)
                   - ks * pen - cst * reld * (pen != 0.0))
            gz = zdd + g
            phd2 = phd * phd
            R2 = (tau - inertia_dot * thd - wing_torque
                  - mb * (rGy * (zdd - hp * cph * phd2 + g) - rGz * hp * sph * phd2))
            R1 = (a * cph * (FL - FR) - tau + mbhp_mchc * sph * gz
                  - mb * hp * thd * thd * (sph * rGz + cph * rGy))
            M12 = mb * hp * (cph * rGz - sph * rGy)
            inv_det = 1.0 / (M11 * inertia - M12 * M12)
            phdd = (inertia * R1 - M12 * R2) * inv_det
            thdd = (M11 * R2 - M12 * R1) * inv_det
            return (zd, zdd, phd, phdd, thd, thdd, (ccmd - cmr) * inv_tmr, vL, aL, vR, aR)

        return rhs

    def step(self, X: Sequence[Any], h: float, g0: Sequence[Any], g1: Sequence[Any],
             g2: Sequence[Any], ccmd: Any, uL: Any, uR: Any) -> list[Any]:
        """One classical RK4 step of length h; g0, g1, g2: ground (zl, zr, vl, vr) at t, t+h/2, t+h."""
        f = self.rhs
        h2 = 0.5 * h
        k1 = f(*X, *g0, ccmd, uL, uR)
        X2 = [x + h2 * k for x, k in zip(X, k1)]
        k2 = f(*X2, *g1, ccmd, uL, uR)
        X3 = [x + h2 * k for x, k in zip(X, k2)]
        k3 = f(*X3, *g1, ccmd, uL, uR)
        X4 = [x + h * k for x, k in zip(X, k3)]
        k4 = f(*X4, *g2, ccmd, uL, uR)
        h6 = h / 6.0
        return [x + h6 * (p + 2.0 * q + 2.0 * r + s)
                for x, p, q, r, s in zip(X, k1, k2, k3, k4)]

    def step_array(self, X: np.ndarray, h: float, g0: Sequence[Any], g1: Sequence[Any],
                   g2: Sequence[Any], ccmd: Any, uL: Any, uR: Any) -> np.ndarray:
        """RK4 on a stacked state (N_STATE, n): 4 array operations per stage instead of 11."""
        f = self.rhs
        h2 = 0.5 * h
        k1 = np.array(f(*X, *g0, ccmd, uL, uR))
        k2 = np.array(f(*(X + h2 * k1), *g1, ccmd, uL, uR))
        k3 = np.array(f(*(X + h2 * k2), *g1, ccmd, uL, uR))
        k4 = np.array(f(*(X + h * k3), *g2, ccmd, uL, uR))
        return X + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)

    # --- quantities derived from a state (arrays or floats) ---------------------------------

    def pivot(self, z: Any, ph: Any) -> tuple[Any, Any]:
        """Absolute (y, height above the ground datum) of P, m."""
        m = self.m
        return (-m.pivot_height * np.sin(ph),
                m.roll_axis_height + z + m.pivot_height * np.cos(ph))

    def boom_points(self, X: Sequence[Any], y_boom: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Absolute (y, height) of boom points given by their lateral position on the unfolded
        boom (left positive), shape (n, k): points outboard of a hinge ride on that wing."""
        m = self.m
        z, ph, th = (np.asarray(X[i], dtype=float).reshape(-1, 1) for i in (IZ, IPHI, ITH))
        bL = np.asarray(self.wing_angle(X[IXL]), dtype=float).reshape(-1, 1)
        bR = np.asarray(self.wing_angle(X[IXR]), dtype=float).reshape(-1, 1)
        y = np.asarray(y_boom, dtype=float).reshape(1, -1)
        yh, dh = m.hinge_lateral, m.hinge_below_pivot
        aL = np.maximum(y - yh, 0.0)
        aR = np.maximum(-y - yh, 0.0)
        py = np.clip(y, -yh, yh) + aL * np.cos(bL) - aR * np.cos(bR)
        pz = -dh + aL * np.sin(bL) + aR * np.sin(bR)
        Py, Pz = self.pivot(z, ph)
        return Py + py * np.cos(th) - pz * np.sin(th), Pz + py * np.sin(th) + pz * np.cos(th)

    def energy(self, X: Sequence[Any]) -> Any:
        """J, mechanical energy with ground at rest and wings fixed (for the no-input check)."""
        m = self.m
        z, zd, ph, phd, th, thd = (np.asarray(X[i], dtype=float) for i in range(6))
        bL, bR = self.wing_angle(np.asarray(X[IXL])), self.wing_angle(np.asarray(X[IXR]))
        cL, sL, cR, sR = np.cos(bL), np.sin(bL), np.cos(bR), np.sin(bR)
        yh, dh = m.hinge_lateral, m.hinge_below_pivot
        inertia = self.I0 + 2 * self.mwl * ((yh * cL - dh * sL) + (yh * cR - dh * sR))
        sGy, sGz = self.mwl / self.mb * (cL - cR), self.sGz0 + self.mwl / self.mb * (sL + sR)
        rGy, rGz = sGy * np.cos(th) - sGz * np.sin(th), sGy * np.sin(th) + sGz * np.cos(th)
        hp = m.pivot_height
        M12 = self.mb * hp * (np.cos(ph) * rGz - np.sin(ph) * rGy)
        kin = 0.5 * (self.M11 * phd ** 2 + 2 * M12 * phd * thd + inertia * thd ** 2) \
            + 0.5 / self.inv_mtot * zd ** 2
        a = m.track_width / 2
        rel = th - ph
        pen = np.maximum(rel - m.roll_stop_angle, 0) + np.minimum(rel + m.roll_stop_angle, 0)
        pot = (0.5 * m.wheel_stiffness * ((z + a * np.sin(ph)) ** 2 + (z - a * np.sin(ph)) ** 2)
               + 0.5 * m.centering_stiffness * rel ** 2 + 0.5 * self.k_stop * pen ** 2
               + GRAVITY * (m.chassis_mass * m.chassis_cg_height + self.mb * hp) * np.cos(ph)
               + GRAVITY * self.mb * rGz)
        return kin + pot
