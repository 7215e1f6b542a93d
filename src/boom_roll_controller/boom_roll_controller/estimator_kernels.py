"""The pendulum estimator's state propagation through a run of steps, compiled by numba, with
the loops over cases and steps inside the compiled code. The numpy path (PendulumEstimator's
step loop) is the reference: each compiled step does its float operations in its order, the
5x5 product summed the way numpy's einsum sums a length-5 row (two interleaved partial sums),
so here the two agree to the last bit (tests/controller/test_estimator_kernels.py).

Which path an estimator takes: $BOOM_ROLL_ESTIMATOR (`numpy`, `compiled`, `auto`), else `auto`
= compiled when numba imports, numpy (said once, as a warning) when it does not (the noble lock
has no numba). numba is imported on first use only: a controller without the pendulum model
never loads it. Compiled code is cached on disk (numba's cache=True).
"""
from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import numpy.typing as npt

from boom_roll_common.backends import backend_name

from .errors import ParameterError

F = npt.NDArray[np.float64]
ENV_VAR = 'BOOM_ROLL_ESTIMATOR'

_numba: Any = None
_tried = False
_warned = False
_kernel: Any = None


def _import_numba() -> Any:
    global _numba, _tried
    if not _tried:
        _tried = True
        try:
            import numba
        except ImportError:  # the noble lock has no numba: the numpy path runs
            numba = None
        _numba = numba
    return _numba


def available() -> bool:
    """Whether numba imports here (the compiled path can run)."""
    return _import_numba() is not None


def resolve_backend(choice: str | None = None) -> str:
    """'numpy' or 'compiled' for `choice` (None: $BOOM_ROLL_ESTIMATOR, else auto)."""
    global _warned
    try:
        name = backend_name(choice, ENV_VAR, 'estimator backend')
    except ValueError as e:
        raise ParameterError(str(e)) from e
    if name == 'numpy':
        return name
    if not available():
        if name == 'compiled':
            raise ParameterError('estimator backend compiled needs numba, which does not import '
                                 'here (use numpy, or auto to fall back)')
        if not _warned:
            warnings.warn('numba does not import: the pendulum estimator runs on the numpy path '
                          '(slower)', RuntimeWarning, stacklevel=2)
            _warned = True
        return 'numpy'
    return 'compiled'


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


def propagate_kernel() -> Any:
    """The compiled _propagate, built (or loaded from numba's cache) on first use."""
    global _kernel
    if _kernel is None:
        numba = _import_numba()
        if numba is None:
            raise ParameterError('the compiled estimator needs numba, which does not import here')
        _kernel = numba.njit(cache=True)(_propagate)
    return _kernel
