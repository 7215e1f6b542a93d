"""The plant's right-hand side (docs/model.md), one definition for every path: `make_rhs(ops,
physics)` binds it to float, numpy or numba-compiled elementwise functions; the machine's
constants come in as an argument (`RhsParams`, plain float tuples), so one compiled version
serves every machine.

`rhs(p, *state, zl, zr, vl, vr, i_cmd, u_left, u_right)` -> the state's derivative (the 19
components of model.STATE_NAMES, floats or arrays). Only +-*/ and the `ops` functions are used.
"""
from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

from boom_roll_common.suspension import Ops, Physics

Fn = Callable[..., Any]

MR_LINEAR, MR_BINGHAM, MR_BOUC_WEN = 0.0, 1.0, 2.0
MR_CODES = {'linear': MR_LINEAR, 'bingham': MR_BINGHAM, 'bouc_wen': MR_BOUC_WEN}


class RhsParams(NamedTuple):
    """The constants of one machine, grouped by the part of the rhs that reads them (floats;
    flags are 0.0 / 1.0, the MR model one of the MR_* codes)."""

    # x0, inv_rc, inv_tc, yh, dh, I0, two_mwl, mwl, l, Jw, mwl_mb, sGz0
    wing: tuple[float, ...]
    # a, kw, cw, inv_mtot, hp, g, mb, M11, mbhp_mchc, flex, cab
    chassis: tuple[float, ...]
    # stop, rd, mr_kind, f0, dfi, vy, inv_v0, inv_delta, inv_lmax, use_lugre, Tc, dTs, inv_vs,
    # s0, s1, tf, inv_vf, kc, cs, ks, cst, inv_tmr, preload, inv_preload_w
    suspension: tuple[float, ...]
    # kq, cq, lq, inv_mq, w_modal, inv_rc
    flex: tuple[float, ...]
    # cab_w2, cab_c, cab_g, cab_e
    cab: tuple[float, ...]


def _wing_part(o: Ops) -> Fn:
    sin, cos = o.sin, o.cos

    def wings(pw: tuple[float, ...], xL: Any, vL: Any, xR: Any, vR: Any, uL: Any, uR: Any) -> tuple[Any, ...]:
        """The wings' angles, rates and accelerations from the cylinders (first-order velocity
        lag), the boom's inertia about P, its rate of change, the wings' reaction torque and
        the boom CG relative to P in the boom frame."""
        x0, inv_rc, inv_tc, yh, dh, I0, two_mwl, mwl, l, Jw, mwl_mb, sGz0 = pw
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
        sGy = mwl_mb * (cL - cR)
        sGz = sGz0 + mwl_mb * (sL + sR)
        return aL, aR, cL, sL, cR, sR, huL, huR, inertia, inertia_dot, wing_torque, sGy, sGz

    return wings


def _suspension_part(o: Ops, ph: Physics) -> Fn:
    rate = o.table_rate
    stop_penetration, yield_split, mr_force = ph.stop_penetration, ph.yield_split, ph.mr_force
    bingham_shape, bouc_wen_rate, lugre, coulomb = ph.bingham_shape, ph.bouc_wen_rate, ph.lugre, ph.coulomb
    suspension_torque, preload_torque = ph.suspension_torque, ph.preload_torque

    def suspension(ps: tuple[float, ...], rel: Any, reld: Any, imr: Any, wmr: Any, zf: Any) -> tuple[Any, Any, Any]:
        """(torque on the boom N*m, dw_mr/dt, dz_fric/dt): centring springs (and their
        preload), dampers, the MR damper (linear table rate, Bingham or Bouc-Wen), friction
        (tanh or LuGre), stops."""
        (stop, rd, mr_kind, f0, dfi, vy, inv_v0, inv_delta, inv_lmax, use_lugre, Tc, dTs, inv_vs,
         s0, s1, tf, inv_vf, kc, cs_, ks, cst, _, preload, inv_pw) = ps
        pen = stop_penetration(rel, stop)
        vd = reld * rd
        c_eq = rate(imr)
        if mr_kind == MR_LINEAR:
            Fmr = c_eq * vd
            dw = 0.0 * wmr
        else:
            Fy, c0 = yield_split(c_eq, imr, f0, dfi, vy)
            if mr_kind == MR_BINGHAM:
                Fmr = mr_force(Fy, bingham_shape(vd, inv_v0), c0, vd)
                dw = 0.0 * wmr
            else:
                dw = bouc_wen_rate(vd, wmr, inv_delta, inv_lmax)
                Fmr = mr_force(Fy, wmr, c0, vd)
        if use_lugre:
            Tf, dzf = lugre(reld, zf, Tc, dTs, inv_vs, s0, s1, inv_lmax)
        else:
            Tf = coulomb(reld, tf, inv_vf)
            dzf = 0.0 * zf
        tau = suspension_torque(rel, reld, Fmr, Tf, pen, kc, cs_, rd, ks, cst)
        if preload != 0.0:
            tau = tau + preload_torque(rel, preload, inv_pw)
        return tau, dw, dzf

    return suspension


def _flex_forces(pf: tuple[float, ...], sth: Any, cth: Any, cL: Any, sL: Any, cR: Any, sR: Any,
                 qL: Any, qdL: Any, qR: Any, qdR: Any) -> tuple[Any, ...]:
    """The modal spring/damper forces on the wings along each wing's normal (absolute angle
    th + bL left, pointing up; bR - th right), the normals' sines and cosines and the forces'
    sum in the absolute frame."""
    kq, cq = pf[0], pf[1]
    sgL, cgL = sth * cL + cth * sL, cth * cL - sth * sL
    sgR, cgR = sR * cth - cR * sth, cR * cth + sR * sth
    FqL = kq * qL + cq * qdL
    FqR = kq * qR + cq * qdR
    Fsy = -FqL * sgL + FqR * sgR
    Fsz = FqL * cgL + FqR * cgR
    return FqL, FqR, sgL, cgL, sgR, cgR, Fsy, Fsz


def _modal(pf: tuple[float, ...], g: float, hp: float, sph: Any, cph: Any, phd2: Any, phdd: Any,
           thdd: Any, zdd: Any, fq: tuple[Any, ...], huL: Any, huR: Any, aL: Any, aR: Any) -> tuple[Any, Any]:
    """The modal masses' accelerations: base acceleration of their points along the wing normals."""
    _, _, lq, inv_mq, _, inv_rc = pf
    FqL, FqR, sgL, cgL, sgR, cgR = fq[:6]
    aPy = hp * (sph * phd2 - cph * phdd)
    aPz = zdd - hp * (sph * phdd + cph * phd2)
    qddL = (-FqL * inv_mq - g * cgL + sgL * aPy - cgL * aPz
            - (huL + lq) * thdd - lq * aL * inv_rc)
    qddR = (-FqR * inv_mq - g * cgR - sgR * aPy - cgR * aPz
            + (huR + lq) * thdd - lq * aR * inv_rc)
    return qddL, qddR


def make_rhs(o: Ops, ph: Physics, flex_forces: Fn = _flex_forces, modal: Fn = _modal) -> Fn:
    """The right-hand side computing with `o` and `ph` (see the module docstring)."""
    sin, cos = o.sin, o.cos
    wings, suspension, coil_rate = _wing_part(o), _suspension_part(o, ph), ph.coil_rate

    def rhs(p: RhsParams, z: Any, zd: Any, ph_: Any, phd: Any, th: Any, thd: Any, imr: Any,
            xL: Any, vL: Any, xR: Any, vR: Any, wmr: Any, zf: Any,
            qL: Any, qdL: Any, qR: Any, qdR: Any, psi: Any, psid: Any,
            zgl: Any, zgr: Any, vgl: Any, vgr: Any,
            icmd: Any, uL: Any, uR: Any) -> tuple[Any, ...]:
        pw, pc, ps, pf, pk = p
        a, kw, cw, inv_mtot, hp, g, mb, M11, mbhp_mchc, flex, cab = pc
        (aL, aR, cL, sL, cR, sR, huL, huR, inertia, inertia_dot, wing_torque,
         sGy, sGz) = wings(pw, xL, vL, xR, vR, uL, uR)
        cth, sth, cph, sph = cos(th), sin(th), cos(ph_), sin(ph_)
        rGy = sGy * cth - sGz * sth
        rGz = sGy * sth + sGz * cth
        # chassis suspension
        FL = -kw * (z + a * sph - zgl) - cw * (zd + a * cph * phd - vgl)
        FR = -kw * (z - a * sph - zgr) - cw * (zd - a * cph * phd - vgr)
        if flex:
            fq = flex_forces(pf, sth, cth, cL, sL, cR, sR, qL, qdL, qR, qdR)
            FqL, FqR, Fsy, Fsz = fq[0], fq[1], fq[6], fq[7]
            zdd = (FL + FR + Fsz + pf[4]) * inv_mtot
            tau_flex = (huL + pf[2]) * FqL - (huR + pf[2]) * FqR
            chassis_flex = -hp * (sph * Fsz + cph * Fsy)
        else:
            fq = (0.0,) * 8
            zdd = (FL + FR) * inv_mtot
            tau_flex = chassis_flex = 0.0
        # boom-chassis: centering springs, dampers, friction, roll stops (on both bodies)
        tau, dw, dzf = suspension(ps, th - ph_, thd - phd, imr, wmr, zf)
        gz = zdd + g
        phd2 = phd * phd
        R2 = (tau + tau_flex - inertia_dot * thd - wing_torque
              - mb * (rGy * (zdd - hp * cph * phd2 + g) - rGz * hp * sph * phd2))
        R1 = (a * cph * (FL - FR) - tau + chassis_flex + mbhp_mchc * sph * gz
              - mb * hp * thd * thd * (sph * rGz + cph * rGy))
        M12 = mb * hp * (cph * rGz - sph * rGy)
        inv_det = 1.0 / (M11 * inertia - M12 * M12)
        phdd = (inertia * R1 - M12 * R2) * inv_det
        thdd = (M11 * R2 - M12 * R1) * inv_det
        if flex:
            qddL, qddR = modal(pf, g, hp, sph, cph, phd2, phdd, thdd, zdd, fq, huL, huR, aL, aR)
        else:
            qddL = qddR = 0.0 * qL
        if cab:
            psidd = -pk[0] * psi - pk[1] * psid + pk[2] * ph_ - pk[3] * phdd
        else:
            psidd = 0.0 * psi
        return (zd, zdd, phd, phdd, thd, thdd, coil_rate(imr, icmd, ps[21]), vL, aL, vR, aR,
                dw, dzf, qdL, qddL, qdR, qddR, psid, psidd)

    return rhs
