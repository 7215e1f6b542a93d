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
            if q < 0:
                continue
            for i in range(5):
                p = phi[q, a, i]
                s = (p[0] * out[a, 0] + p[2] * out[a, 2]) + p[4] * out[a, 4]
                y[i] = s + (p[1] * out[a, 1] + p[3] * out[a, 3]) + gam[q, a, i] * tau[a, j]
            k = kappa[a] * dw[a, j]
            y[1] += k
            y[3] -= k
            for i in range(5):
                out[a, i] = y[i]
    return out


propagate = Kernel(_propagate)
