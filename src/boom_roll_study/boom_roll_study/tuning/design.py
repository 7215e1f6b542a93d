"""The search space and the Latin hypercube design over the controller parameters.

Ranges come from the controller's own parameter specs (boom_roll_controller.params.PARAMETERS),
never copied: a dimension's box is the spec's [min, max], optionally narrowed (SEARCH_CAPS, or
the user's --range) but never widened. The triggered damping is searched as a rate (kN*s/m,
the table is far from linear in current) and written as the current the damper table gives,
rounded to the 1 mA the CAN command carries.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import qmc

from boom_roll_common.damper import current_to_rate, rate_to_current
from boom_roll_controller.errors import ParameterError
from boom_roll_controller.params import CHASSIS_STYLES, SPECS, ControllerParams, check_value
from boom_roll_study.tuning.errors import SearchSpaceError

RATE_DIM = 'triggered_rate_kNs_m'
# The dimensions searched, in design-column order. RATE_DIM stands for triggered_current.
DIM_NAMES = (RATE_DIM, 'hold_time', 'ramp_time', 'chassis_rate_deadband', 'severity_gate')
# The dims each style reads: skyhook has no hold, ramp or dead band (its rate follows the
# boom's motion every tick). The others take their defaults, so settings that differ only
# there are the same case (one cache entry) and the preset carries no dead parameters.
USED_DIMS: Mapping[str, tuple[str, ...]] = {
    **{s: DIM_NAMES for s in CHASSIS_STYLES if s != 'skyhook'},
    'skyhook': (RATE_DIM, 'severity_gate'),
}
# Upper limits inside the specs' ranges. The specs allow 10 s holds and 0.2 rad/s dead bands,
# but a trigger that fires about once a chassis roll period (2-5 s) held for > 2 s is constant
# damping, and a dead band or gate above the suite's chassis roll rates never fires: samples
# there would all land on the two trivial ends.
SEARCH_CAPS: Mapping[str, float] = {
    'hold_time': 2.0,                            # s
    'ramp_time': 2.0,                            # s
    'chassis_rate_deadband': math.radians(2.0),  # rad/s
    'severity_gate': math.radians(1.5),          # rad/s
}
# Rounding of every value that becomes a parameter: keeps cache keys stable and lets the
# written preset reproduce the evaluated setting exactly.
DECIMALS: Mapping[str, int] = {'triggered_current': 3, 'hold_time': 3, 'ramp_time': 3,
                               'chassis_rate_deadband': 5, 'severity_gate': 5}


@dataclass(frozen=True)
class Dim:
    """One searched dimension: box [lo, hi] in `unit`."""

    name: str
    lo: float
    hi: float
    unit: str

    def value(self, u: float) -> float:
        """The value at unit coordinate u in [0, 1]."""
        return self.lo + float(np.clip(u, 0.0, 1.0)) * (self.hi - self.lo)

    def unit_coord(self, v: float) -> float:
        return 0.0 if self.hi == self.lo else (v - self.lo) / (self.hi - self.lo)


def _spec_box(name: str) -> tuple[float, float, str]:
    if name == RATE_DIM:
        spec = SPECS['triggered_current']
        assert spec.min is not None and spec.max is not None
        return (float(current_to_rate(spec.min)) / 1e3, float(current_to_rate(spec.max)) / 1e3,
                'kN*s/m')
    spec = SPECS[name]
    assert spec.min is not None and spec.max is not None
    return spec.min, spec.max, spec.unit


@dataclass(frozen=True)
class Setting:
    """One point of the design: a chassis style and the searched values (by DIM_NAMES)."""

    style: str
    values: tuple[float, ...]

    def get(self, name: str) -> float:
        return self.values[DIM_NAMES.index(name)]

    def params(self, base: ControllerParams | None = None) -> ControllerParams:
        """The ControllerParams of this setting on top of `base` (default: the spec defaults)."""
        changes: dict[str, object] = {'style': self.style}
        for name, v in zip(DIM_NAMES, self.values):
            if name not in USED_DIMS[self.style]:
                continue
            if name == RATE_DIM:
                changes['triggered_current'] = round(float(rate_to_current(v * 1e3)),
                                                     DECIMALS['triggered_current'])
            else:
                changes[name] = round(v, DECIMALS[name])
        return (base or ControllerParams()).replace(**changes)

    def label(self) -> str:
        """The setting in words, the dims its style uses only (human units)."""
        words = {RATE_DIM: f'{self.get(RATE_DIM):.0f} kN*s/m',
                 'hold_time': f'hold {self.get("hold_time"):.2f} s',
                 'ramp_time': f'ramp {self.get("ramp_time"):.2f} s',
                 'chassis_rate_deadband': 'dead band '
                 f'{math.degrees(self.get("chassis_rate_deadband")):.2f} deg/s',
                 'severity_gate': f'gate {math.degrees(self.get("severity_gate")):.2f} deg/s'}
        return ', '.join([f'style {self.style}'] + [words[n] for n in USED_DIMS[self.style]])


@dataclass(frozen=True)
class SearchSpace:
    """The styles and the boxes of DIM_NAMES."""

    styles: tuple[str, ...]
    dims: tuple[Dim, ...]

    def setting(self, style: str, unit: Sequence[float]) -> Setting:
        """The setting at unit coordinates `unit` (one per dim, clipped to [0, 1])."""
        if style not in self.styles:
            raise SearchSpaceError(f'style {style!r} not in the search space: allowed '
                                   f'{", ".join(self.styles)}')
        return Setting(style, tuple(d.value(u) for d, u in zip(self.dims, unit)))

    def unit(self, s: Setting) -> np.ndarray:
        """Unit coordinates of a setting."""
        return np.array([d.unit_coord(v) for d, v in zip(self.dims, s.values)])

    def setting_of(self, p: ControllerParams) -> Setting | None:
        """The setting that `p` is (to the rounding of DECIMALS), or None if its style is not
        searched, a value it reads lies outside the box, or it differs from the defaults in
        anything else (then it is not a point of this space)."""
        if p.style not in self.styles:
            return None
        values = []
        for d in self.dims:
            v = float(current_to_rate(p.triggered_current)) / 1e3 if d.name == RATE_DIM \
                else float(getattr(p, d.name))
            if d.name in USED_DIMS[p.style] and not (d.lo - 1e-9 <= v <= d.hi + 1e-9):
                return None
            values.append(min(max(v, d.lo), d.hi))
        s = Setting(p.style, tuple(values))
        rounded = p.replace(**{n: round(getattr(p, n), k) for n, k in DECIMALS.items()})
        return s if s.params() == rounded else None


def search_space(styles: Sequence[str] = CHASSIS_STYLES,
                 ranges: Mapping[str, tuple[float, float]] | None = None) -> SearchSpace:
    """The search space: `styles` (from the controller's CHASSIS_STYLES) and a box per dim,
    the spec's range narrowed by SEARCH_CAPS and then by `ranges` (name -> (lo, hi), in the
    dim's unit). Raises SearchSpaceError for an unknown style or dim, or a range that leaves
    the spec's."""
    bad = [s for s in styles if s not in CHASSIS_STYLES]
    if bad or not styles:
        raise SearchSpaceError(f'styles {list(styles)!r} invalid: allowed a non-empty subset of '
                               f'{", ".join(CHASSIS_STYLES)}')
    ranges = dict(ranges or {})
    unknown = set(ranges) - set(DIM_NAMES)
    if unknown:
        raise SearchSpaceError(f'unknown search dimension(s) {sorted(unknown)}; known: '
                               f'{", ".join(DIM_NAMES)}')
    dims = []
    for name in DIM_NAMES:
        lo, hi, unit = _spec_box(name)
        hi = min(hi, SEARCH_CAPS.get(name, hi))
        if name in ranges:
            rlo, rhi = (float(v) for v in ranges[name])
            slo, shi, _ = _spec_box(name)
            if not (slo <= rlo < rhi <= shi):
                raise SearchSpaceError(f'range of {name!r} = [{rlo:g}, {rhi:g}] invalid: need '
                                       f'lo < hi inside the allowed [{slo:g}, {shi:g}] {unit}')
            if name != RATE_DIM:
                try:
                    check_value(name, rlo, '--range')
                    check_value(name, rhi, '--range')
                except ParameterError as e:
                    raise SearchSpaceError(str(e)) from None
            lo, hi = rlo, rhi
        dims.append(Dim(name, lo, hi, unit))
    return SearchSpace(tuple(styles), tuple(dims))


def latin_hypercube(space: SearchSpace, n: int, seed: int) -> list[Setting]:
    """n settings from a seeded Latin hypercube over the dims plus one column for the style
    (stratified too: every style gets n / n_styles samples, give or take one)."""
    if n < 1:
        raise SearchSpaceError(f'number of samples {n} invalid: need at least 1')
    # seed= (not rng=, scipy >= 1.15 only): Ubuntu 24.04 ships scipy 1.11; the same samples
    u = qmc.LatinHypercube(d=len(space.dims) + 1, seed=np.random.default_rng(seed)).random(n)
    k = len(space.styles)
    return [space.setting(space.styles[min(int(row[0] * k), k - 1)], row[1:]) for row in u]
