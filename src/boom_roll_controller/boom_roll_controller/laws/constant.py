"""Style 'constant' (the study's style 1, the production machine): the default rate always."""
from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from boom_roll_common.samples import DamperMode

from .base import B, ControlLaw, LawStep, TickInputs

if TYPE_CHECKING:
    from ..params import ControllerParams


class ConstantLaw(ControlLaw):
    """Never raises the rate; needs no input (it never fails safe)."""

    key = 'constant'

    @classmethod
    def trigger(cls, p: ControllerParams) -> str:
        return ''

    def configure(self, plist: Sequence[ControllerParams], mask: B) -> None:
        self.n = len(plist)

    def rate(self, state: None, inp: TickInputs) -> LawStep:
        return LawStep(inp.default_rate, np.full(self.n, int(DamperMode.DEFAULT), dtype=np.int64), None)
