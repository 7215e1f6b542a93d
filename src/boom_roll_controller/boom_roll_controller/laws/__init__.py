"""The control laws, by style name: the table the core, the parameter specs (so the node's
declaration and --help) and the study tables read.

A new law is one module (a `ControlLaw` subclass: its inputs, parameter groups and `rate`) and
one row in LAWS. Several styles may share one law class (the trigger family); the core runs
one instance per class, over the cases of all its styles.
"""
from __future__ import annotations

from .base import ControlLaw, LawStep, Overlay, Plugin, TickInputs
from .constant import ConstantLaw
from .estimated import EstimatedLaw
from .skyhook import SkyhookLaw
from .trigger import TriggerLaw, WingTrigger

LAWS: dict[str, type[ControlLaw]] = {
    'constant': ConstantLaw,
    'wing': TriggerLaw,
    '2': TriggerLaw,
    '3': TriggerLaw,
    '4': TriggerLaw,
    '5': TriggerLaw,
    '6': TriggerLaw,
    'skyhook': SkyhookLaw,
    'estimated': EstimatedLaw,
}
# Triggers that run beside a case's law where its parameters ask for them.
OVERLAYS: tuple[type[Overlay], ...] = (WingTrigger,)


def style_names() -> tuple[str, ...]:
    """Every style name, in table order."""
    return tuple(LAWS)


def law_classes() -> tuple[type[ControlLaw], ...]:
    """The distinct law classes, in table order."""
    return tuple(dict.fromkeys(LAWS.values()))


def output_names() -> frozenset[str]:
    """The names of every value a law adds to ControlOutput."""
    return frozenset(name for cls in law_classes() for name in cls.outputs)


def law_for(style: str) -> type[ControlLaw]:
    """The law class of a style (KeyError names the known styles)."""
    try:
        return LAWS[style]
    except KeyError:
        raise KeyError(f'unknown style {style!r}; known: {", ".join(LAWS)}') from None


__all__ = ['LAWS', 'OVERLAYS', 'ControlLaw', 'LawStep', 'Overlay', 'Plugin', 'TickInputs', 'law_classes',
           'law_for', 'output_names', 'style_names']
