"""MessageCodec.raws: the struct path for whole-byte little-endian signals gives cantools' raw
values exactly; every other layout is left to cantools."""
from __future__ import annotations

import random

import cantools
import pytest
from cantools.database.can import Message, Signal
from cantools.database.conversion import BaseConversion

from boom_roll_bridge.codec import MessageCodec, _byte_aligned_unpack


def _signal(name: str, start: int, length: int, signed: bool = False,
            byte_order: str = 'little_endian', is_float: bool = False) -> Signal:
    return Signal(name, start, length, byte_order=byte_order, is_signed=signed,  # type: ignore[arg-type]
                  conversion=BaseConversion.factory(is_float=is_float))


def _codec(message: Message, mapped: list[str]) -> MessageCodec:
    mc = MessageCodec(message)
    mc.signals = dict.fromkeys(mapped)  # type: ignore[arg-type]  # raws reads only the names
    mc.compile()
    return mc


def _payloads(length: int) -> list[bytes]:
    rng = random.Random(7)
    fixed = [bytes(length), b'\xff' * length, bytes(range(length)), b'\x80' * length]
    return fixed + [bytes(rng.randrange(256) for _ in range(length)) for _ in range(200)]


def test_every_mapped_message_of_the_project_dbc(codec) -> None:  # noqa: ANN001  # conftest fixture
    mapped = [mc for mc in codec._by_name.values() if mc.signals]
    assert any(mc._unpack is not None for mc in mapped), 'no message on the struct path: vacuous'
    for mc in mapped:
        for data in _payloads(mc.length):
            reference = mc.message.decode(data, decode_choices=False, scaling=False)
            raws = mc.raws(data)
            assert {name: raws[name] for name in mc.signals} == {
                name: reference[name] for name in mc.signals}, (mc.name, data.hex())


@pytest.mark.parametrize('signals,mapped', [
    ([_signal('a', 0, 16), _signal('b', 16, 16, signed=True)], ['b', 'a']),
    ([_signal('a', 8, 8, signed=True), _signal('b', 32, 32), _signal('c', 2, 4)], ['a', 'b']),
    ([_signal('a', 0, 64, signed=True)], ['a']),
    ([_signal('a', 56, 8), _signal('b', 0, 8)], ['a', 'b']),
])
def test_struct_path_equals_cantools(signals: list[Signal], mapped: list[str]) -> None:
    message = Message(0x100, 'M', 8, signals)
    mc = _codec(message, mapped)
    assert mc._unpack is not None
    for data in _payloads(8):
        reference = message.decode(data, decode_choices=False, scaling=False)
        assert dict(mc.raws(data)) == {name: reference[name] for name in mapped}


@pytest.mark.parametrize('signal', [
    _signal('a', 4, 16),  # not on a byte boundary
    _signal('a', 0, 12),  # not a whole number of bytes
    _signal('a', 7, 16, byte_order='big_endian'),
    _signal('a', 0, 32, is_float=True),
])
def test_other_layouts_are_cantools(signal: Signal) -> None:
    message = Message(0x100, 'M', 8, [signal])
    assert _byte_aligned_unpack(message, ['a']) is None
    mc = _codec(message, ['a'])
    for data in _payloads(8)[:20]:
        expected = message.decode(data, decode_choices=False, scaling=False)['a']
        assert repr(mc.raws(data)['a']) == repr(expected)  # repr: NaN equals NaN


def test_a_multiplexed_message_is_cantools(tmp_path) -> None:  # noqa: ANN001
    dbc = tmp_path / 'mux.dbc'
    dbc.write_text('VERSION ""\n\nBU_: A\n\nBO_ 256 M: 8 A\n SG_ Mux M : 0|8@1+ (1,0) [0|255] "" A\n'
                   ' SG_ V m1 : 8|16@1+ (1,0) [0|65535] "" A\n')
    message = cantools.database.load_file(str(dbc)).get_message_by_name('M')
    assert _byte_aligned_unpack(message, ['Mux']) is None
