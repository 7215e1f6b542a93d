"""The compiled plant: plant_rhs's right-hand side and the classical RK4 step compiled by
numba, with the loop over cases inside the compiled code. It compiles the very definitions the
numpy path runs (plant_rhs.make_rhs and boom_roll_common.suspension, on float ops), so the two
paths differ only by rounding (the numpy path stays the reference, tests hold them to 1e-9).

Which path a Simulation takes: its `plant` argument, else $BOOM_ROLL_PLANT (`numpy`,
`compiled`, `auto`), else `auto` = compiled when numba imports, numpy (said once, as a
warning) when it does not. Compiled code is cached on disk (numba's cache=True): the first
process compiles, the next ones load it; the cache key includes a hash of the physics sources,
so a change there compiles anew.
"""
from __future__ import annotations

import time
import warnings
from typing import Any

import numpy as np
import numpy.typing as npt

from boom_roll_common import suspension
from boom_roll_common.backends import BACKENDS as BACKENDS
from boom_roll_common.backends import backend_name, register_reachable, source_stamp

from . import plant_rhs
from .errors import SimulationError
from .machine import load_machine
from .model import IXL, IXR, N_STATE, Plant

F = npt.NDArray[np.float64]
ENV_VAR = 'BOOM_ROLL_PLANT'



def _import_numba() -> Any:
    try:
        import numba
        import numba.extending
    except ImportError:  # the noble lock has no numba: the numpy path runs
        return None
    return numba


numba: Any = _import_numba()

_warned = False


def available() -> bool:
    """Whether numba imports here (the compiled path can run)."""
    return numba is not None


def resolve_backend(choice: str | None = None) -> str:
    """'numpy' or 'compiled' for a Simulation's `plant` argument (None: $BOOM_ROLL_PLANT,
    else auto)."""
    global _warned
    try:
        name = backend_name(choice, ENV_VAR, 'plant')
    except ValueError as e:
        raise SimulationError(str(e)) from e
    if name == 'compiled' and numba is None:
        raise SimulationError('plant = compiled needs numba, which does not import here '
                              '(use numpy, or auto to fall back)')
    if name == 'auto':
        if numba is None:
            if not _warned:
                warnings.warn('numba does not import: the plant runs on the numpy path (slower)',
                              RuntimeWarning, stacklevel=2)
                _warned = True
            return 'numpy'
        return 'compiled'
    return name


def _build() -> tuple[Any, Any]:
    """The compiled kernels (numba dispatchers): one RK4 step, and a run of steps."""
    ops, phys = suspension.SCALAR_OPS, suspension.SCALAR
    global _RHS
    _RHS = plant_rhs.make_rhs(ops, phys)
    # every Python function the kernel reaches becomes callable from compiled code
    register_reachable(numba, [_RHS, _rk4_case], 'numpy', (suspension.__name__, plant_rhs.__name__))
    return _kernels(source_stamp([suspension, plant_rhs]))


_RHS: Any = None  # the rhs the kernel calls, a global: numba resolves it when it compiles


def _rk4_case(X: F, out: F, j: int, h: float, G: F, row: int, c: float, ul: float, ur: float,
              stroke: float, p: Any, x: F, xs: F, acc: F) -> None:
    """One RK4 step of case j: X[:, j] -> out[:, j]; ground rows row, row + 1, row + 2 of G
    (4, rows, n) at t, t + h/2, t + h; the cylinders stop at their stroke ends. x, xs, acc:
    scratch (N_STATE,)."""
    for q in range(N_STATE):
        x[q] = X[q, j]
    if (x[IXL] >= stroke and ul > 0) or (x[IXL] <= 0 and ul < 0):
        ul = 0.0
    if (x[IXR] >= stroke and ur > 0) or (x[IXR] <= 0 and ur < 0):
        ur = 0.0
    h2, h6 = 0.5 * h, h / 6.0
    for stage in range(4):
        r = row if stage == 0 else (row + 2 if stage == 3 else row + 1)
        s = x if stage == 0 else xs
        k = _RHS(p, s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8], s[9], s[10], s[11],
                 s[12], s[13], s[14], s[15], s[16], s[17], s[18],
                 G[0, r, j], G[1, r, j], G[2, r, j], G[3, r, j], c, ul, ur)
        w = 1.0 if stage == 0 or stage == 3 else 2.0
        step = h if stage == 2 else h2
        for q in range(N_STATE):
            kq = k[q]
            acc[q] = kq if stage == 0 else acc[q] + w * kq
            xs[q] = x[q] + step * kq
    for q in range(N_STATE):
        out[q, j] = x[q] + h6 * acc[q]


def _kernels(stamp: str) -> tuple[Any, Any]:
    # `stamp` is the kernels' one closure cell: numba's cache key hashes the cells, so the
    # compiled code is keyed by the physics sources as well as by this file
    def rk4(X: F, h: float, G: F, row: int, ccmd: F, uL: F, uR: F, stroke: float, p: Any) -> F:
        """One RK4 step of every case j of X (N_STATE, n) (see _rk4_case)."""
        if len(stamp) == 0:
            raise ValueError('no source stamp')
        out = np.empty_like(X)
        x, xs, acc = np.empty(N_STATE), np.empty(N_STATE), np.empty(N_STATE)
        for j in range(X.shape[1]):
            _rk4_case(X, out, j, h, G, row, ccmd[j], uL[j], uR[j], stroke, p, x, xs, acc)
        return out

    def rk4_run(X: F, h: float, G: F, row: int, ccmd: F, uL: F, uR: F, stroke: float,
                p: Any) -> F:
        """len(ccmd) RK4 steps of every case from X (N_STATE, n): step s reads ground rows
        row + 2 s .. row + 2 s + 2 and inputs ccmd[s], uL[s], uR[s] (n,); returns the states
        after each step (steps, N_STATE, n)."""
        if len(stamp) == 0:
            raise ValueError('no source stamp')
        n_steps, n = ccmd.shape[0], X.shape[1]
        traj = np.empty((n_steps, N_STATE, n))
        x, xs, acc = np.empty(N_STATE), np.empty(N_STATE), np.empty(N_STATE)
        for s in range(n_steps):
            src = X if s == 0 else traj[s - 1]
            dst = traj[s]
            for j in range(n):
                _rk4_case(src, dst, j, h, G, row + 2 * s, ccmd[s, j], uL[s, j], uR[s, j], stroke,
                          p, x, xs, acc)
        return traj

    jit = numba.njit(cache=True, error_model='numpy')
    return jit(rk4), jit(rk4_run)


_KERNELS: tuple[Any, Any] | None = None


def _kernels_built() -> tuple[Any, Any]:
    global _KERNELS
    if _KERNELS is None:
        if numba is None:
            raise SimulationError('the compiled plant needs numba, which does not import here')
        _KERNELS = _build()
    return _KERNELS


def rk4_kernel() -> Any:
    """The compiled RK4 step kernel, built on first use (numba must import)."""
    return _kernels_built()[0]


def rk4_run_kernel() -> Any:
    """The compiled kernel of a run of RK4 steps, built on first use (numba must import)."""
    return _kernels_built()[1]


def warm_up() -> float:
    """Compile both kernels (or load them from numba's cache) by one step of a level machine
    at rest; returns the wall time it took (s)."""
    t0 = time.perf_counter()
    m = load_machine('30m')
    plant = Plant(m, scalar=False)
    X = np.asarray(plant.nominal_state(), dtype=np.float64).reshape(N_STATE, 1)
    stepper = CompiledStepper(plant.rhs_params(), 1, m.cylinder_stroke)
    stepper.step(X, 0.01, np.zeros((4, 3, 1)), 0, 0.0, 0.0, 0.0)
    zero = np.zeros((1, 1))
    rk4_run_kernel()(X, 0.01, np.zeros((4, 3, 1)), 0, zero, zero, zero, stepper.stroke, stepper.p)
    return time.perf_counter() - t0


class CompiledStepper:
    """RK4 steps of one plant's cases through the compiled kernel (state (N_STATE, n))."""

    def __init__(self, params: plant_rhs.RhsParams, n: int, stroke: float) -> None:
        self.kernel = rk4_kernel()
        self.p = tuple(tuple(float(v) for v in part) for part in params)
        self.n, self.stroke = n, float(stroke)
        self._zeros = np.zeros(n)
        self._one = [np.zeros(1) for _ in range(3)]  # one case: the inputs' buffers

    def _arr(self, v: Any, slot: int) -> F:
        """v as an (n,) float array: arrays as they are, a float broadcast."""
        if isinstance(v, np.ndarray) and v.shape == (self.n,) and v.dtype == np.float64:
            return v
        if self.n == 1:
            b = self._one[slot]
            b[0] = v
            return b
        if isinstance(v, float) and v == 0.0:
            return self._zeros
        return np.broadcast_to(np.asarray(v, dtype=np.float64), (self.n,)).copy()

    def step(self, X: F, h: float, G: F, row: int, ccmd: Any, uL: Any, uR: Any) -> F:
        """X after one step of h (s); G: the ground table (4, rows, n), rows row..row + 2."""
        out: F = self.kernel(X, h, G, row, self._arr(ccmd, 0), self._arr(uL, 1), self._arr(uR, 2),
                             self.stroke, self.p)
        return out
