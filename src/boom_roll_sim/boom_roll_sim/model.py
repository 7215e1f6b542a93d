"""The plant: rear-view (roll-plane) rigid bodies, vectorised over cases.

Bodies: the chassis (heave z, roll phi about a roll axis O at axle height, on one lumped
spring/damper per side at +-track/2), the boom (absolute roll theta about the effective pivot
P of the twin-link suspension, P fixed on the chassis center frame at pivot_height above O),
and two wings hinged to the boom's center section whose fold angles follow their hydraulic
cylinders kinematically (the cylinder supplies whatever force the motion needs, so the
reaction torques on the boom are real). Equations: docs/model.md.

State (19 components, STATE_NAMES, each a float for one case or an array (n,)): chassis heave
and roll, boom roll (absolute) and their rates; the coil current i_mr; both wing cylinders'
extension and rate; the MR damper's Bouc-Wen state w_mr and the friction's LuGre bristle
state z_fric; both wings' flex mode q and its rate; the cab's roll on its mounts and its rate.
The same right-hand side runs on Python floats (one case: no numpy call overhead) and on
numpy arrays (a batch): only +-*/ and the `ops` functions are used; the suspension's physics
(damper, friction, stops, coil lag) is boom_roll_common.suspension's.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from boom_roll_common.suspension import ARRAY, ARRAY_OPS, SCALAR, SCALAR_OPS, table_rate_array

from .errors import MachineError
from .machine import MachineParams
from .plant_rhs import MR_CODES, RhsParams, make_rhs

GRAVITY = 9.81  # m/s^2
STATE_NAMES = ('z', 'z_dot', 'phi', 'phi_dot', 'theta', 'theta_dot', 'i_mr',
               'x_left', 'v_left', 'x_right', 'v_right',
               'w_mr', 'z_fric', 'q_left', 'qd_left', 'q_right', 'qd_right', 'psi_cab', 'psid_cab')
N_STATE = len(STATE_NAMES)
(IZ, IZD, IPHI, IPHID, ITH, ITHD, IIMR, IXL, IVL, IXR, IVR,
 IWMR, IZF, IQL, IQDL, IQR, IQDR, IPSI, IPSID) = range(N_STATE)
ICMR = IIMR  # the MR state: the damper coil current (A), first-order lag of the command


def cantilever_mode(xi: Any) -> Any:
    """First bending mode shape of a uniform cantilever at xi = s / L (0 root, 1 tip)."""
    b, sg = 1.87510407, 0.734095514
    x = b * np.asarray(xi, dtype=float)
    return np.cosh(x) - np.cos(x) - sg * (np.sinh(x) - np.sin(x))


def chassis_roll_inertia(m: MachineParams, boom_mass: float) -> float:
    """kg*m^2, the chassis' roll inertia about the roll axis O, the boom's mass (kg) carried
    at the pivot P."""
    return (m.chassis_roll_inertia + m.chassis_mass * m.chassis_cg_height ** 2
            + boom_mass * m.pivot_height ** 2)


def chassis_roll_mode(m: MachineParams) -> tuple[float, float, float, float]:
    """(roll stiffness N*m/rad, roll damping N*m*s/rad, gravity's negative stiffness N*m/rad,
    roll inertia kg*m^2) of the chassis roll mode alone, the whole boom rigid at P: the
    wheels' springs and dampers at +-track/2 and the weights above O."""
    a = m.track_width / 2
    kg = (m.chassis_mass * m.chassis_cg_height + m.boom_mass * m.pivot_height) * GRAVITY
    return (2 * m.wheel_stiffness * a * a, 2 * m.wheel_damping * a * a, kg,
            chassis_roll_inertia(m, m.boom_mass))


@dataclass(frozen=True)
class MRDamper:
    """The MR damper set as a function of damper velocity (m/s) and coil current (A), total
    force (N) of the set: F = F_y(I) s + c0(I) v with s = tanh(v / v0) (Bingham) or the
    Bouc-Wen (Dahl) state w (steady sliding: w = sign v). The split of the table's equivalent
    rate c(I) at the reference velocity v_ref: yield fraction f(I), linear in I between the
    0 A and 2 A values, c0 = c(I) - f c(I), F_y = f c(I) v_ref / s_ref (s_ref = tanh(v_ref/v0)
    for Bingham, 1 for Bouc-Wen), so that F(v_ref) / v_ref = c(I) at every current."""

    kind: str
    v_ref: float
    f0: float
    f2: float
    v0: float
    delta: float

    @classmethod
    def of(cls, m: MachineParams) -> MRDamper:
        return cls(m.mr_model, m.mr_reference_velocity, m.mr_yield_fraction_0A,
                   m.mr_yield_fraction_2A, m.mr_smoothing_velocity, m.mr_preyield_displacement)

    @property
    def s_ref(self) -> float:
        return math.tanh(self.v_ref / self.v0) if self.kind == 'bingham' else 1.0

    def split(self, i: Any) -> tuple[Any, Any]:
        """(F_y N, c0 N*s/m) at coil current i (A); linear model: (0, c(I))."""
        c = table_rate_array(i)
        if self.kind == 'linear':
            return 0.0 * c, c
        return ARRAY.yield_split(c, np.clip(i, 0.0, 2.0), self.f0, (self.f2 - self.f0) * 0.5,
                                 self.v_ref / self.s_ref)

    def force(self, v: Any, i: Any, w: Any = None) -> Any:
        """N, total damper force at velocity v (m/s), current i (A); Bouc-Wen: state w
        (None: steady sliding, w = sign v)."""
        fy, c0 = self.split(i)
        if self.kind == 'linear':
            return c0 * v
        if self.kind == 'bingham':
            return ARRAY.mr_force(fy, ARRAY.bingham_shape(v, 1.0 / self.v0), c0, v)
        return ARRAY.mr_force(fy, np.sign(v) if w is None else w, c0, v)


class Plant:
    """Right-hand side and RK4 step of the plant; see the module docstring for the state.

    `roll_stops=False` removes the stop contacts (the boom release check from beyond them)."""

    def __init__(self, m: MachineParams, scalar: bool, roll_stops: bool = True) -> None:
        self.m = m
        self.ops = SCALAR_OPS if scalar else ARRAY_OPS
        self.phys = SCALAR if scalar else ARRAY
        self.table_rate = self.ops.table_rate
        self.scalar = scalar
        self.flex = bool(m.wing_flex_enabled)
        mw, l, yh, dh = m.wing_mass, m.wing_cg_from_hinge, m.hinge_lateral, m.hinge_below_pivot
        # wing flex: a modal mass mq at wing_flex_point lq along each wing, on a spring and
        # damper normal to the wing; the rigid rest of the wing keeps the wing's total mass,
        # first moment and inertia about the hinge
        mq = m.wing_flex_modal_mass if self.flex else 0.0
        lq = m.wing_flex_point
        if self.flex:
            if lq > m.wing_length:
                raise MachineError(f'wing_flex_point {lq} m is beyond the wing ({m.wing_length} m)')
            first = mw * l - mq * lq
            jh = mw * l * l + m.wing_inertia - mq * lq * lq
            mw_r = mw - mq
            l_r = first / mw_r if mw_r > 0 else -1.0
            jw_r = jh - mw_r * l_r * l_r
            if mw_r <= 0 or first <= 0 or jw_r < 0:
                raise MachineError(f'wing_flex_modal_mass {mq} kg at {lq} m leaves no rigid wing '
                                   f'(mass {mw_r:g} kg, first moment {first:g} kg*m, inertia '
                                   f'{jw_r:g} kg*m^2)')
        else:
            mw_r, l_r, jw_r = mw, l, m.wing_inertia
        self.mq, self.lq = mq, lq
        self.wing_rigid = (mw_r, l_r, jw_r)
        omega = 2.0 * math.pi * m.wing_flex_frequency
        self.kq = mq * omega * omega
        self.cq = 2.0 * m.wing_flex_damping_ratio * mq * omega
        # static sag of the modal mass with the wing level (the sensors are referred to it)
        self.q_ref = -mq * GRAVITY / self.kq if self.flex else 0.0
        self.mb = m.center_mass + 2.0 * mw_r  # rigid boom (the modal masses are own bodies)
        self.mwl = mw_r * l_r
        self.I0 = (m.center_inertia + m.center_mass * m.center_cg_below_pivot ** 2
                   + 2.0 * (mw_r * (yh * yh + dh * dh + l_r * l_r) + jw_r))
        self.sGz0 = (-m.center_mass * m.center_cg_below_pivot - 2.0 * mw_r * dh) / self.mb
        self.M11 = chassis_roll_inertia(m, self.mb)
        self.inv_mtot = 1.0 / (m.chassis_mass + self.mb)
        self.inv_rc = 1.0 / m.cylinder_lever_arm
        self.inv_tau_cyl = 1.0 / m.cylinder_time_constant
        self.inv_tau_mr = 1.0 / max(m.mr_time_constant, 1e-3)
        self.k_stop = m.roll_stop_stiffness if roll_stops else 0.0
        self.c_stop = m.roll_stop_damping if roll_stops else 0.0
        self.mr = MRDamper.of(m)
        # the cab's own roll on its mounts (the GPS sits on the cab roof), one-way driven by
        # the chassis: psi'' = -wc^2 psi - 2 zeta wc psi' + g_c phi - e phi''
        self.cab = bool(m.cab_enabled)
        wc = 2.0 * math.pi * m.cab_roll_frequency
        self.cab_w2, self.cab_c = wc * wc, 2.0 * m.cab_damping_ratio * wc
        self.cab_g, self.cab_e = m.cab_gravity_rate, m.cab_inertia_ratio
        self.rhs = self._make_rhs()
        self._geometry: dict[bytes, tuple[Any, ...]] = {}

    def wing_angle(self, x: Any) -> Any:
        """rad, fold angle (positive raised) for cylinder extension x (m)."""
        return (x - self.m.cylinder_rest_extension) * self.inv_rc

    def command(self, current: Any) -> Any:
        """The plant input for a damper current (A): the coil current command itself."""
        return current

    def full_state(self, z: Any, zd: Any, ph: Any, phd: Any, th: Any, thd: Any, i_mr: Any,
                   xl: Any, vl: Any, xr: Any, vr: Any) -> list[Any]:
        """A full state from the rigid-body part; the friction and damper states at rest
        (zero), the wing flex at its static sag for the wing and boom angles given."""
        zero = 0.0 * z
        qL, qR = self.static_flex(th, xl, xr)
        psi = self.cab_g * ph / self.cab_w2 if self.cab else zero
        return [z, zd, ph, phd, th, thd, i_mr, xl, vl, xr, vr, zero, zero, qL, zero, qR, zero,
                psi, zero]

    def static_flex(self, th: Any, xl: Any, xr: Any) -> tuple[Any, Any]:
        """m, the modal coordinates in static equilibrium (gravity along each wing normal)."""
        if not self.flex:
            return 0.0 * th, 0.0 * th
        bL, bR = self.wing_angle(xl), self.wing_angle(xr)
        return (self.q_ref * np.cos(th + bL), self.q_ref * np.cos(bR - th))

    def nominal_state(self) -> list[float]:
        """The level machine at rest, wings flat (floats)."""
        x0 = self.m.cylinder_rest_extension
        return [float(v) for v in self.full_state(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                                                  x0, 0.0, x0, 0.0)]

    def damping_rate(self, X: Sequence[Any]) -> Any:
        """N*s/m, the table rate of the coil current (the equivalent rate at v_ref)."""
        return table_rate_array(np.asarray(X[IIMR], dtype=float))

    def damper_force(self, X: Sequence[Any]) -> Any:
        """N, total MR damper force (positive opposes a positive relative roll rate)."""
        v = (np.asarray(X[ITHD], dtype=float) - np.asarray(X[IPHID], dtype=float)) \
            * self.m.damper_lever_arm
        return self.mr.force(v, np.asarray(X[IIMR], dtype=float), np.asarray(X[IWMR], dtype=float))

    def rhs_params(self) -> RhsParams:
        """The machine's constants as the right-hand side reads them (plant_rhs)."""
        m, mr = self.m, self.mr
        mb, mwl = self.mb, self.mwl
        _, l, Jw = self.wing_rigid
        hp, g, flex = m.pivot_height, GRAVITY, self.flex
        # MR damper (docs/model.md): linear table rate, Bingham or Bouc-Wen (Dahl, n = 1); the
        # hysteretic states relax no faster than relaxation_rate_max (keeps RK4 at dt = 0.01 s
        # stable); Coulomb friction smoothed over +-friction_velocity, or LuGre
        return RhsParams(
            wing=(m.cylinder_rest_extension, self.inv_rc, self.inv_tau_cyl, m.hinge_lateral,
                  m.hinge_below_pivot, self.I0, 2.0 * mwl, mwl, l, Jw, mwl / mb, self.sGz0),
            chassis=(m.track_width / 2, m.wheel_stiffness, m.wheel_damping, self.inv_mtot, hp, g, mb,
                     self.M11, mb * hp + m.chassis_mass * m.chassis_cg_height, float(flex), float(self.cab)),
            suspension=(m.roll_stop_angle, m.damper_lever_arm, MR_CODES[mr.kind], mr.f0,
                        (mr.f2 - mr.f0) * 0.5, mr.v_ref / mr.s_ref, 1.0 / mr.v0, 1.0 / mr.delta,
                        1.0 / m.relaxation_rate_max, float(m.friction_model == 'lugre'),
                        m.suspension_friction, m.friction_breakaway - m.suspension_friction,
                        1.0 / m.stribeck_velocity, m.bristle_stiffness, m.bristle_damping,
                        m.suspension_friction, 1.0 / m.friction_velocity, m.centering_stiffness,
                        m.suspension_damping, self.k_stop, self.c_stop, self.inv_tau_mr,
                        m.centering_preload, 1.0 / m.centering_preload_play),
            flex=(self.kq, self.cq, self.lq, 1.0 / self.mq if flex else 0.0,
                  2.0 * self.mq * g,  # the modal masses' weight, carried by the wheel preload
                  self.inv_rc),
            cab=(self.cab_w2, self.cab_c, self.cab_g, self.cab_e))

    def _make_rhs(self) -> Callable[..., tuple[Any, ...]]:
        """The rhs of the state and inputs alone (the constants bound), with this plant's
        elementwise functions and table rate."""
        return partial(make_rhs(self.ops._replace(table_rate=self.table_rate), self.phys), self.rhs_params())

    def step(self, X: Sequence[Any], h: float, g0: Sequence[Any], g1: Sequence[Any],
             g2: Sequence[Any], ccmd: Any, uL: Any, uR: Any) -> list[Any]:
        """One classical RK4 step of length h; g0, g1, g2: ground (zl, zr, vl, vr) at t, t+h/2,
        t+h; ccmd: the coil current command (A)."""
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
        """RK4 on a stacked state (N_STATE, n): 4 array operations per stage."""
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

    def _boom_geometry(self, y_boom: np.ndarray) -> tuple[Any, ...]:
        """The parts of boom_points that depend on the points alone (kept per point set: the
        sensors ask at every ultrasonic sample): distance outboard of each hinge, the position
        on the center section, the mode shape there and its normalisation."""
        y = np.asarray(y_boom, dtype=float).reshape(1, -1)
        key = y.tobytes()
        got = self._geometry.get(key)
        if got is None:
            yh, L = self.m.hinge_lateral, self.m.wing_length
            aL = np.maximum(y - yh, 0.0)
            aR = np.maximum(-y - yh, 0.0)
            modes = ((cantilever_mode(np.minimum(aL / L, 1.0)), cantilever_mode(np.minimum(aR / L, 1.0)),
                      1.0 / float(cantilever_mode(self.lq / L))) if self.flex else (None, None, 1.0))
            got = self._geometry[key] = (aL, aR, np.clip(y, -yh, yh), *modes)
        return got

    def boom_points(self, X: Sequence[Any], y_boom: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Absolute (y, height) of boom points given by their lateral position on the unfolded
        boom (left positive), shape (n, k): points outboard of a hinge ride on that wing, and
        with wing flex they move along the wing normal by the modal deflection (relative to
        the level static sag) times the cantilever mode shape."""
        m = self.m
        z, ph, th = (np.asarray(X[i], dtype=float).reshape(-1, 1) for i in (IZ, IPHI, ITH))
        bL = np.asarray(self.wing_angle(X[IXL]), dtype=float).reshape(-1, 1)
        bR = np.asarray(self.wing_angle(X[IXR]), dtype=float).reshape(-1, 1)
        aL, aR, center, modeL, modeR, norm = self._boom_geometry(y_boom)
        dh = m.hinge_below_pivot
        py = center + aL * np.cos(bL) - aR * np.cos(bR)
        pz = -dh + aL * np.sin(bL) + aR * np.sin(bR)
        if self.flex:
            dL = (np.asarray(X[IQL], dtype=float).reshape(-1, 1) - self.q_ref) * modeL * norm
            dR = (np.asarray(X[IQR], dtype=float).reshape(-1, 1) - self.q_ref) * modeR * norm
            py = py - dL * np.sin(bL) + dR * np.sin(bR)
            pz = pz + dL * np.cos(bL) + dR * np.cos(bR)
        Py, Pz = self.pivot(z, ph)
        return Py + py * np.cos(th) - pz * np.sin(th), Pz + py * np.sin(th) + pz * np.cos(th)

    def energy(self, X: Sequence[Any]) -> Any:
        """J, mechanical energy with ground at rest and wings fixed (for the no-input check):
        rigid bodies, springs, gravity, the modal masses of the wing flex (normal motion), the
        friction bristles (sigma0 z^2 / 2), the centring preload (p w ln cosh(rel / w)) and the
        Bouc-Wen state (F_y delta w^2 / 2)."""
        m = self.m
        z, zd, ph, phd, th, thd = (np.asarray(X[i], dtype=float) for i in range(6))
        bL, bR = self.wing_angle(np.asarray(X[IXL])), self.wing_angle(np.asarray(X[IXR]))
        cL, sL, cR, sR = np.cos(bL), np.sin(bL), np.cos(bR), np.sin(bR)
        yh, dh = m.hinge_lateral, m.hinge_below_pivot
        huL, huR = yh * cL - dh * sL, yh * cR - dh * sR
        inertia = self.I0 + 2 * self.mwl * (huL + huR)
        sGy, sGz = self.mwl / self.mb * (cL - cR), self.sGz0 + self.mwl / self.mb * (sL + sR)
        rGy, rGz = sGy * np.cos(th) - sGz * np.sin(th), sGy * np.sin(th) + sGz * np.cos(th)
        hp = m.pivot_height
        M12 = self.mb * hp * (np.cos(ph) * rGz - np.sin(ph) * rGy)
        kin = 0.5 * (self.M11 * phd ** 2 + 2 * M12 * phd * thd + inertia * thd ** 2) \
            + 0.5 / self.inv_mtot * zd ** 2
        a = m.track_width / 2
        rel = th - ph
        pen = ARRAY.stop_penetration(rel, m.roll_stop_angle)
        pot = (0.5 * m.wheel_stiffness * ((z + a * np.sin(ph)) ** 2 + (z - a * np.sin(ph)) ** 2)
               + 0.5 * m.centering_stiffness * rel ** 2 + 0.5 * self.k_stop * pen ** 2
               + GRAVITY * (m.chassis_mass * m.chassis_cg_height + self.mb * hp) * np.cos(ph)
               + GRAVITY * self.mb * rGz)
        if self.flex:
            vPy, vPz = -hp * np.cos(ph) * phd, zd - hp * np.sin(ph) * phd
            lq = self.lq
            for q, qd, s_, c_, hu, sgn in (
                    (X[IQL], X[IQDL], np.sin(th + bL), np.cos(th + bL), huL, 1.0),
                    (X[IQR], X[IQDR], np.sin(bR - th), np.cos(bR - th), huR, -1.0)):
                q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
                ny = -s_ if sgn > 0 else s_
                vn = ny * vPy + c_ * vPz + sgn * (hu + lq) * thd + qd
                kin = kin + 0.5 * self.mq * vn ** 2
                # height of the modal point above P moves by q along the normal, and with the
                # boom roll through the rigid point's own height
                pot = pot + 0.5 * self.kq * q ** 2 + GRAVITY * self.mq * (c_ * q + hp * np.cos(ph))
                py_, pz_ = sgn * (yh + lq * np.cos(bL if sgn > 0 else bR)), \
                    -dh + lq * np.sin(bL if sgn > 0 else bR)
                pot = pot + GRAVITY * self.mq * (py_ * np.sin(th) + pz_ * np.cos(th))
        if m.centering_preload != 0.0:
            w = m.centering_preload_play
            pot = pot + m.centering_preload * w * np.log(np.cosh(rel / w))
        if m.friction_model == 'lugre':
            pot = pot + 0.5 * m.bristle_stiffness * np.asarray(X[IZF], dtype=float) ** 2
        if m.mr_model == 'bouc_wen':
            fy, _ = self.mr.split(np.asarray(X[IIMR], dtype=float))
            pot = pot + 0.5 * fy * self.mr.delta * np.asarray(X[IWMR], dtype=float) ** 2
        return kin + pot
