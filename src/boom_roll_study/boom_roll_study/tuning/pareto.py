"""The Pareto front of (height ratio, chassis increase), both minimised, and its plot."""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt


def pareto_front(points: npt.ArrayLike) -> npt.NDArray[np.int64]:
    """Indices of the non-dominated rows of `points` (n, k), all objectives minimised, sorted
    by the first objective. A row is dominated when another is <= in every objective and < in
    one; of equal rows only the first is kept (settings that differ only in parameters their
    style ignores score the same); rows with a NaN are never on the front."""
    p = np.asarray(points, dtype=float)
    if p.ndim != 2:
        raise ValueError(f'points must be a 2-D array (n, k), got shape {p.shape}')
    finite = np.all(np.isfinite(p), axis=1)
    others = p[finite]
    keep: list[int] = []
    for i in np.nonzero(finite)[0]:
        dominated = np.any(np.all(others <= p[i], axis=1) & np.any(others < p[i], axis=1))
        if not dominated and not any(np.array_equal(p[i], p[j]) for j in keep):
            keep.append(int(i))
    idx = np.array(keep, dtype=np.int64)
    return idx[np.lexsort(p[idx].T[::-1])] if idx.size else idx


def plot_front(path: str | Path, points: npt.ArrayLike, front: Sequence[int],
               origin: Sequence[str], references: Mapping[str, tuple[float, float]],
               chosen: tuple[float, float], max_chassis_increase: float, title: str) -> None:
    """PNG of every evaluated setting (height ratio vs chassis increase in %), the front, the
    references, the constraint line and the chosen setting."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    p = np.asarray(points, dtype=float)
    kinds = np.asarray(origin)
    fig, ax = plt.subplots(figsize=(7.5, 5.0), dpi=110)
    try:
        for kind, style in (('sample', dict(c='0.6', s=12, label='Latin hypercube samples')),
                            ('optimiser', dict(c='tab:blue', s=14, marker='x',
                                               label='optimiser evaluations'))):
            sel = kinds == kind
            if np.any(sel):
                ax.scatter(p[sel, 1] * 100, p[sel, 0], **style)  # type: ignore[arg-type]
        f = p[list(front)]
        ax.step(f[:, 1] * 100, f[:, 0], where='pre', c='tab:red', lw=1.2)
        ax.scatter(f[:, 1] * 100, f[:, 0], c='tab:red', s=22, label='Pareto front', zorder=3)
        for (name, (h, c)), m in zip(references.items(), 'sD^v<>'):
            ax.scatter([c * 100], [h], marker=m, s=50, edgecolors='k', facecolors='none',
                       label=name, zorder=4)
        ax.scatter([chosen[1] * 100], [chosen[0]], marker='*', s=180, c='gold', edgecolors='k',
                   label='chosen (tuned preset)', zorder=5)
        ax.axvline(max_chassis_increase * 100, c='k', ls=':', lw=1,
                   label=f'chassis limit {max_chassis_increase * 100:g} %')
        ax.set_xlabel('chassis roll StDev increase over constant 0 A (%, family-weighted geometric '
                      'mean)')
        ax.set_ylabel('boom height error: StDev R2 / constant 0 A (family-weighted)')
        ax.set_title(title, fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc='best')
        fig.tight_layout()
        fig.savefig(str(path))
    finally:
        plt.close(fig)
