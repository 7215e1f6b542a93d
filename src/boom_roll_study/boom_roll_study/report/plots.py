"""PNG figures with matplotlib's Agg backend (no display needed): run time series with the
trigger events marked, bars comparing runs or groups, and overlays of two series."""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from boom_roll_sim.metrics import RAISED_MODES, RunSeries
from boom_roll_study.report import events
from boom_roll_study.report.tables import SPECS

DEG = 180.0 / math.pi


def _plt():  # type: ignore[no-untyped-def]
    import matplotlib

    matplotlib.use('Agg', force=True)
    import matplotlib.pyplot as plt

    return plt


def run_timeseries(path: Path, s: RunSeries, window: tuple[float, float], title: str = '',
                   sensor: str = 'R2') -> Path:
    """Chassis roll, boom angle to ground (deg), `sensor` height (m) and damper current (A)
    over `window`; raised-damping periods shaded and trigger events as dashed lines."""
    plt = _plt()
    t, cr, ag = events.filtered_angles(s, window)
    fig, ax = plt.subplots(4, 1, sharex=True, figsize=(9, 8))
    ax[0].plot(t, cr * DEG, color='tab:blue')
    ax[0].set_ylabel('chassis roll\n[deg]')
    ax[1].plot(t, ag * DEG, color='tab:green')
    ax[1].axhline(0.0, color='0.6', lw=0.8)
    ax[1].set_ylabel('boom angle to\nground [deg]')
    hw = (s.heights_t >= window[0] - 1e-9) & (s.heights_t <= window[1] + 1e-9)
    if sensor in s.height_names:
        h = s.heights[hw, s.height_names.index(sensor)]
        ax[2].plot(s.heights_t[hw], h, '.', ms=2, color='tab:orange')
        drop = ~np.isfinite(h)
        if np.any(drop):
            ax[2].plot(s.heights_t[hw][drop], np.full(drop.sum(), s.target_height), 'x',
                       color='tab:red', ms=3, label='out of range')
            ax[2].legend(loc='upper right', fontsize=8)
        ax[2].axhline(s.target_height, color='0.6', lw=0.8)
    ax[2].set_ylabel(f'{sensor} height\n[m]')
    cw = (s.command_t >= window[0] - 1e-9) & (s.command_t <= window[1] + 1e-9)
    if np.any(cw):
        ax[3].step(s.command_t[cw], s.current[cw], where='post', color='tab:purple')
        raised = np.isin(s.mode[cw], RAISED_MODES)
        ax[3].fill_between(s.command_t[cw], 0, 2.0, where=raised, step='post', color='tab:purple',
                           alpha=0.12, lw=0)
    ax[3].set_ylabel('damper current\n[A]')
    ax[3].set_ylim(-0.05, 2.1)
    for te in events.trigger_events(s, window):
        for a in ax:
            a.axvline(te, color='tab:red', ls='--', lw=0.7)
    ax[3].set_xlabel('time [s]')
    ax[0].set_title(title)
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def bars(path: Path, names: Sequence[str], values: Sequence[float], key: str,
         errors: Sequence[float] | None = None, letters: Mapping[str, str] | None = None,
         title: str = '', reference: Mapping[str, float] | None = None) -> Path:
    """Bar chart of one metric (display units of `key`), optional error bars (same units as
    values, SI), letters above the bars and reference values (SI) as black ticks."""
    plt = _plt()
    spec = SPECS.get(key)
    f = spec.factor if spec else 1.0
    fig, ax = plt.subplots(figsize=(max(4.0, 0.8 * len(names) + 2), 3.6))
    x = np.arange(len(names))
    v = np.asarray(values, dtype=float) * f
    err = None if errors is None else np.asarray(errors, dtype=float) * f
    ax.bar(x, v, yerr=err, capsize=3, color='tab:blue', alpha=0.8, label='this project')
    if reference:
        ref = [reference.get(n, math.nan) * f for n in names]
        ax.plot(x, ref, 'k_', ms=22, mew=2, label='study')
        ax.legend(fontsize=8)
    if letters:
        top = np.nanmax(v + (err if err is not None else 0)) if v.size else 0
        for i, n in enumerate(names):
            ax.text(i, (v[i] + (err[i] if err is not None else 0)) + 0.02 * top, letters.get(n, ''),
                    ha='center', va='bottom', fontsize=9)
    ax.set_xticks(x)
    ax.set_xticklabels(names, rotation=30 if len(names) > 4 else 0, ha='right' if len(names) > 4 else 'center')
    ax.set_ylabel(f'{spec.label} [{spec.unit}]' if spec else key)
    ax.set_title(title)
    ax.grid(axis='y', alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def overlay(path: Path, panels: Sequence[tuple[str, np.ndarray, np.ndarray, np.ndarray]],
            labels: tuple[str, str] = ('field', 'sim'), title: str = '') -> Path:
    """One panel per (ylabel, t, a, b): a and b overlaid (already in display units)."""
    plt = _plt()
    fig, ax = plt.subplots(len(panels), 1, sharex=True, figsize=(9, 2.0 * len(panels) + 1))
    ax = np.atleast_1d(ax)
    for a, (ylabel, t, x, y) in zip(ax, panels):
        a.plot(t, x, color='k', lw=1.0, label=labels[0])
        a.plot(t, y, color='tab:red', lw=1.0, ls='--', label=labels[1])
        a.set_ylabel(ylabel)
        a.grid(alpha=0.3)
    ax[0].legend(loc='upper right', fontsize=8)
    ax[0].set_title(title)
    ax[-1].set_xlabel('time [s]')
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def lines(path: Path, x: Sequence[float], curves: Mapping[str, Sequence[float]], xlabel: str,
          ylabel: str, title: str = '', markers: bool = True) -> Path:
    """Curves over a common x (already in display units)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for name, y in curves.items():
        ax.plot(x, y, 'o-' if markers else '-', ms=4, label=name)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
