"""The one guard blind catches go through: what each helper catches, hands on and lets pass,
and that no other source file catches blindly (ruff's BLE001 gate, checked here as well for
the forms ruff does not flag: suppress(Exception), a bare except)."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

from boom_roll_common.guard import contained, converted, noted

SRC = Path(__file__).resolve().parents[2] / 'src'


def test_contained_hands_the_error_to_report_and_ends_the_block() -> None:
    seen: list[Exception] = []
    after = []
    with contained(seen.append):
        raise KeyError('bad field')
    after.append('ran on')
    assert [type(e) for e in seen] == [KeyError] and after == ['ran on']


def test_contained_lets_keyboard_interrupt_through() -> None:
    seen: list[Exception] = []
    with pytest.raises(KeyboardInterrupt), contained(seen.append):
        raise KeyboardInterrupt
    assert seen == []


def test_contained_report_may_raise_its_own_error() -> None:
    def report(error: Exception) -> None:
        raise RuntimeError(f'converted: {error}')

    with pytest.raises(RuntimeError, match='converted: boom'), contained(report):
        raise ValueError('boom')


def test_converted_raises_the_callers_error_chained_and_keeps_its_own() -> None:
    with pytest.raises(LookupError, match='file x: ZeroDivisionError') as info, \
            converted(lambda e: LookupError(f'file x: {type(e).__name__}')):
        _ = 1 / 0
    assert isinstance(info.value.__cause__, ZeroDivisionError)
    with pytest.raises(OSError, match='kept'), converted(lambda e: LookupError('no'), keep=(OSError,)):
        raise OSError('kept')


def test_noted_records_then_raises_unchanged() -> None:
    seen: list[Exception] = []
    with pytest.raises(ValueError, match='bug'), noted(seen.append):
        raise ValueError('bug')
    assert [str(e) for e in seen] == ['bug']


def _names(node: ast.expr | None) -> set[str]:
    if node is None:
        return {'(bare)'}
    items = node.elts if isinstance(node, ast.Tuple) else [node]
    return {item.id for item in items if isinstance(item, ast.Name)}


def _blind_catches(path: Path) -> list[int]:
    """Lines of handlers catching Exception/BaseException (or bare) that do not end in a bare
    `raise` (a clean-up that re-raises is no catch), and of suppress(Exception)."""
    lines = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.ExceptHandler) and _names(node.type) & {'Exception', 'BaseException', '(bare)'}:
            last = node.body[-1]
            if not (isinstance(last, ast.Raise) and last.exc is None):
                lines.append(node.lineno)
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Name | ast.Attribute)
              and getattr(node.func, 'id', getattr(node.func, 'attr', '')) == 'suppress'
              and any(_names(arg) & {'Exception', 'BaseException'} for arg in node.args)):
            lines.append(node.lineno)
    return lines


def test_no_blind_catch_outside_the_guard() -> None:
    found = {str(path.relative_to(SRC)): lines for path in sorted(SRC.rglob('*.py'))
             if path != SRC / 'boom_roll_common' / 'boom_roll_common' / 'guard.py'
             and (lines := _blind_catches(path))}
    assert found == {}
