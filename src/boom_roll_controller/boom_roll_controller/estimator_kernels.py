"""The pendulum estimator's state propagation through a run of steps, compiled by numba
(compiled.py chooses the path), with the loops over cases and steps inside the compiled code.
The numpy path (PendulumEstimator's step loop) is the reference: each compiled step does its
float operations in its order, the 5x5 product summed the way numpy's einsum sums a length-5
row (two interleaved partial sums), so here the two agree to the last bit
(tests/controller/test_compiled_core.py).
"""
from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .compiled import Kernel

F = npt.NDArray[np.float64]


def step_row(out: F, a: int, p: F, g: F, tau: float, k: float, y: F) -> None:
    """Row a of out (n, 5) over one step: x <- p x + g tau (p (5, 5), g (5,) the step's
    discretisation), then the rate impulse k (+ on theta', - on eta'); y: scratch (5,)."""
    for i in range(5):
        r = p[i]
        s = (r[0] * out[a, 0] + r[2] * out[a, 2]) + r[4] * out[a, 4]
        y[i] = s + (r[1] * out[a, 1] + r[3] * out[a, 3]) + g[i] * tau
    y[1] += k
    y[3] -= k
    for i in range(5):
        out[a, i] = y[i]


def _propagate(x: F, phi: F, gam: F, kidx: npt.NDArray[np.int64], tau: F, dw: F, kappa: F) -> F:
    """x (n, 5) propagated through the steps j of kidx (n, J): row a takes step j with the
    discretisation kidx[a, j] of phi (K, n, 5, 5) and gam (K, n, 5), torque tau[a, j] held and
    the rate impulse kappa[a] dw[a, j] (a negative index: no step)."""
    n, steps = kidx.shape
    out = x.copy()
    y = np.empty(5)
    for a in range(n):
        for j in range(steps):
            q = kidx[a, j]
            if q >= 0:
                step_row(out, a, phi[q, a], gam[q, a], tau[a, j], kappa[a] * dw[a, j], y)
    return out


propagate = Kernel(_propagate, uses=(step_row,))
