"""CTest of boom_roll_msgs (`colcon test`): every msg/*.msg became an importable Python class
with its C type support, carrying exactly the fields and constants the .msg file declares."""
from __future__ import annotations

import importlib
from pathlib import Path

import pytest
from rosidl_adapter.parser import parse_message_file

PACKAGE = 'boom_roll_msgs'
MSG_DIR = Path(__file__).resolve().parents[1] / 'msg'
MSG_FILES = sorted(MSG_DIR.glob('*.msg'))


def test_the_package_has_its_messages() -> None:
    assert len(MSG_FILES) >= 6, MSG_DIR


@pytest.mark.parametrize('path', MSG_FILES, ids=lambda p: p.stem)
def test_the_generated_class_has_the_fields_and_constants_of_its_msg_file(path: Path) -> None:
    spec = parse_message_file(PACKAGE, str(path))
    cls = getattr(importlib.import_module(f'{PACKAGE}.msg'), path.stem)
    assert list(cls.get_fields_and_field_types()) == [f.name for f in spec.fields]
    for constant in spec.constants:
        assert getattr(cls, constant.name) == constant.value, constant.name
    cls.__class__.__import_type_support__()  # loads the C extension a publisher would need
    assert cls._TYPE_SUPPORT is not None
    message = cls()
    assert all(hasattr(message, f.name) for f in spec.fields)
