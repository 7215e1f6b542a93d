"""metadata.yaml as the checkpoints render it (libyaml): the mapping rosbags' ruamel writes."""
from __future__ import annotations

import contextlib
from pathlib import Path

import pytest
from rosbags.rosbag2 import Reader
from ruamel.yaml import YAML

from boom_roll_recorder import writer as writer_module
from boom_roll_recorder.typestore import MessageTypes
from boom_roll_recorder.writer import BagWriter, StorageFormat


@pytest.fixture(scope='module')
def types() -> MessageTypes:
    return MessageTypes()


def _bag(path: Path, storage: StorageFormat, types: MessageTypes) -> dict[str, object]:
    Float64 = types.typestore.types['std_msgs/msg/Float64']
    with BagWriter(path, storage=storage, fsync=False) as bag:
        ids = [bag.add_topic(topic, types.definition('std_msgs/msg/Float64'))
               for topic in ('/a', '/b/with_a_long_name_' + 'x' * 90)]
        for k in range(30):
            data = bytes(types.typestore.serialize_cdr(Float64(data=float(k)), 'std_msgs/msg/Float64'))
            bag.write(ids[k % 2], 1_000_000_000 + k, data)
            if k == 10:
                bag.checkpoint()
    loaded = YAML(typ='safe').load((path / 'metadata.yaml').read_text())
    assert isinstance(loaded, dict)
    return loaded


@pytest.mark.parametrize('storage', list(StorageFormat))
def test_checkpoint_metadata_is_the_mapping_ruamel_writes(tmp_path, types, storage, monkeypatch):
    fast = _bag(tmp_path / 'fast' / 'bag', storage, types)
    with monkeypatch.context() as patch:
        patch.setattr(writer_module, '_libyaml_metadata', contextlib.nullcontext)
        ruamel = _bag(tmp_path / 'ruamel' / 'bag', storage, types)
    assert fast == ruamel
    assert fast['rosbag2_bagfile_information']['message_count'] == 30  # type: ignore[index]
    with Reader(tmp_path / 'fast' / 'bag') as reader:
        assert reader.message_count == 30
    # rosbags' own YAML class is back after each checkpoint
    assert writer_module.rosbags_writer.YAML is YAML  # type: ignore[attr-defined]
