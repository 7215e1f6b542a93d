"""Codec.decode_all's per-identifier routes against a reference decoder that looks everything up
per frame (the message by identifier, the raw values by name, the latest values in one dict):
the same samples and the same counters for a random stream of mapped, foreign, short, remote,
error and command frames, on the struct path and on cantools', with the route table full."""
from __future__ import annotations

import dataclasses
import math
import random
from pathlib import Path
from typing import Any

import can
import numpy as np
import pytest
from cantools.database import DecodeError

from boom_roll_bridge import codec as codec_module
from boom_roll_bridge.codec import NAN, Codec, DecodeStats, load_codec
from boom_roll_common.samples import BoomSample, ChassisSample, HeightsSample, SensorSample

REPO = Path(__file__).resolve().parents[2]
CONFIGS = [REPO / 'config' / 'bridge.yaml', Path(__file__).resolve().parent / 'files' / 'other_sprayer.yaml']


class Reference:
    """The codec's decoding spelled out per frame: the oracle the routes must equal."""

    def __init__(self, codec: Codec) -> None:
        self.codec, self.stats = codec, DecodeStats()
        self.latest: dict[tuple[str, str], tuple[float, float]] = {}

    def decode_all(self, frame: can.Message, stamp: float | None = None) -> list[SensorSample]:
        c, st = self.codec, self.stats
        if frame.is_error_frame or frame.is_remote_frame:
            st.ignored += 1
            return []
        mc = c.lookup(frame.arbitration_id, frame.is_extended_id)
        if mc is None and not c.is_command_id(frame.arbitration_id, frame.is_extended_id):
            st.unknown_id += 1
            return []
        if mc is None or mc is c.command_message or not mc.signals:
            st.ignored += 1
            return []
        if len(frame.data) != mc.length:
            st.wrong_length += 1
            return []
        try:
            raws = mc.message.decode(bytes(frame.data), decode_choices=False, scaling=False)
        except DecodeError:
            st.undecodable += 1
            return []
        st.decoded += 1
        t = float(frame.timestamp)
        for name, sc in mc.signals.items():
            value = mc.value(sc, raws[name])
            st.special_values += not math.isfinite(value)
            self.latest[(mc.name, name)] = (value, t)
        samples = [self._assemble(kind, t, t if stamp is None else stamp) for kind in mc.completes]
        st.samples += len(samples)
        return samples

    def _get(self, message: str, signal: str, t: float, max_age: float) -> float:
        value, at = self.latest.get((message, signal), (NAN, -math.inf))
        return value if t - at <= max_age else NAN

    def _assemble(self, kind: str, t: float, stamp: float) -> SensorSample:
        config = self.codec.config
        if kind == 'heights':
            spec_h = config.heights
            assert spec_h is not None
            h = np.array([self._get(s.ref.message, s.ref.signal, t, spec_h.max_age_s) for s in spec_h.sensors])
            return HeightsSample(stamp, tuple(s.name for s in spec_h.sensors),
                                 np.array([s.position_m for s in spec_h.sensors]), h, np.isfinite(h),
                                 spec_h.target_height_m)
        spec = config.chassis if kind == 'chassis' else config.boom
        assert spec is not None
        v = {f: self._get(r.message, r.signal, t, spec.max_age_s) for f, r in spec.fields.items()}
        flags = {flag: all(math.isfinite(v[f]) for f in names) for flag, names in spec.flags.items()}
        if kind == 'chassis':
            return ChassisSample(stamp, v['roll'], v.get('roll_rate', NAN), v.get('pitch', NAN),
                                 v.get('yaw_rate', NAN), v.get('speed', NAN), spec.source, flags['valid'])
        return BoomSample(stamp, v['roll'], v.get('roll_rate', NAN), v.get('left_cylinder_extension', NAN),
                          v.get('left_cylinder_rate', NAN), v.get('right_cylinder_extension', NAN),
                          v.get('right_cylinder_rate', NAN), flags['roll_valid'], flags['cylinders_valid'])


def stream(codec: Codec, n: int, seed: int) -> list[can.Message]:
    """Frames of every kind in time order, gaps up to 0.6 s (some values go stale)."""
    rng = random.Random(seed)
    messages = [codec.message(name).message for name in codec._by_name]
    t, frames = 1.7e9 + rng.random(), []
    for _ in range(n):
        t += rng.choice([0.0, 0.001, 0.01, 0.05, 0.6])
        m = rng.choice(messages)
        arbitration_id, extended = m.frame_id, bool(m.is_extended_frame)
        data = bytes(rng.choice([0, 0xFF, rng.randrange(256)]) for _ in range(m.length))
        kind = rng.random()
        if kind < 0.03:  # another source address (J1939 by PGN)
            arbitration_id = (arbitration_id & ~0xFF) | rng.randrange(256) if extended else arbitration_id
        elif kind < 0.05:  # an identifier of another format (most are in no DBC)
            arbitration_id, extended = rng.randrange(0x800), not extended
        elif kind < 0.08:
            data = data[:rng.randrange(len(data))]
        frames.append(can.Message(timestamp=t, arbitration_id=arbitration_id, is_extended_id=extended,
                                  data=data, is_remote_frame=0.08 <= kind < 0.1,
                                  is_error_frame=0.1 <= kind < 0.11, check=False))
    return frames


def plain(sample: SensorSample) -> tuple[Any, ...]:
    """A sample's fields with arrays as tuples and NaN as a string: == compares them exactly."""
    def one(x: Any) -> Any:
        if isinstance(x, np.ndarray):
            return tuple(one(v) for v in x.tolist())
        return 'nan' if isinstance(x, float) and math.isnan(x) else x

    return (type(sample).__name__, *(one(getattr(sample, f.name)) for f in dataclasses.fields(sample)))


def decoded(decoder: Any, frames: list[can.Message], stamped: bool) -> list[tuple[Any, ...]]:
    return [plain(s) for f in frames
            for s in decoder.decode_all(f, *([f.timestamp + 1e-7] if stamped else []))]


@pytest.mark.parametrize('config', CONFIGS, ids=lambda p: p.stem)
@pytest.mark.parametrize('path', ['struct', 'cantools'])
@pytest.mark.parametrize('stamped', [False, True])
def test_routes_decode_as_the_reference(config: Path, path: str, stamped: bool) -> None:
    codec, reference = load_codec(str(config)), Reference(load_codec(str(config)))
    if path == 'cantools':
        for mc in codec._by_name.values():
            mc._unpack = None
    frames = stream(codec, 3000, seed=len(config.stem) + stamped)
    ours = decoded(codec, frames, stamped)
    assert ours == decoded(reference, frames, stamped)
    assert codec.stats == reference.stats
    st = codec.stats
    assert min(st.decoded, st.unknown_id, st.wrong_length, st.ignored, st.special_values) > 0, st
    assert len({s[0] for s in ours}) == 3, 'a sample type never completed: vacuous'


def test_more_identifiers_than_the_route_table_holds(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(codec_module, 'MAX_ROUTES', 3)
    codec, reference = load_codec(str(CONFIGS[0])), Reference(load_codec(str(CONFIGS[0])))
    frames = stream(codec, 2000, seed=5)
    assert decoded(codec, frames, False) == decoded(reference, frames, False)
    assert codec.stats == reference.stats and len(codec._routes) == 3


def test_samples_carry_the_given_stamp_and_age_by_the_frame_time() -> None:
    codec = load_codec(str(CONFIGS[0]))
    mc = codec.message(codec.config.chassis.publish_on)  # type: ignore[union-attr]
    frame = can.Message(timestamp=100.0, arbitration_id=mc.message.frame_id, is_extended_id=True,
                        data=bytes(mc.length))
    (sample,) = codec.decode_all(frame, stamp=99.5)
    assert isinstance(sample, ChassisSample) and sample.stamp == 99.5
    assert math.isnan(sample.roll_rate)  # ARI never came: no value, whatever the stamp
    (later,) = codec.decode_all(can.Message(timestamp=100.2, arbitration_id=mc.message.frame_id,
                                            is_extended_id=True, data=bytes(mc.length)))
    assert later.stamp == 100.2
