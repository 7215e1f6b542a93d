"""rosbag2 metadata as YAML text: metadata.yaml from the storage's text, and the dumper the bag
writer has rosbags' Writer.close render it with (PyYAML's libyaml emitter instead of ruamel's).
No rclpy here."""
from __future__ import annotations

import textwrap
from typing import IO, Any

import yaml


def metadata_yaml_text(bagfile_information: str) -> str:
    """metadata.yaml from the ``rosbag2_bagfile_information`` YAML rosbags hands its storage."""
    return 'rosbag2_bagfile_information:\n' + textwrap.indent(bagfile_information, '  ') + '\n'


_CDumper: Any = getattr(yaml, 'CSafeDumper', yaml.SafeDumper)  # libyaml's emitter where built


class _MetadataDumper(_CDumper):  # type: ignore[misc]
    """PyYAML's safe dumper with its implicit-tag resolution remembered per scalar: the
    metadata of every checkpoint holds the same few hundred strings (topic names, types, QoS
    keys), and resolving each took a third of the dump. A pure function of its arguments."""

    _resolved: dict[tuple[object, str, tuple[bool, bool]], str] = {}
    _REMEMBERED = 4096  # scalars (counts and times change at every checkpoint: bounded)

    def resolve(self, kind: object, value: object, implicit: object) -> object:
        if not isinstance(value, str) or not isinstance(implicit, tuple):
            return super().resolve(kind, value, implicit)
        key = (kind, value, implicit)
        tag = self._resolved.get(key)
        if tag is None:
            if len(self._resolved) >= self._REMEMBERED:
                self._resolved.clear()
            tag = self._resolved[key] = super().resolve(kind, value, implicit)
        return tag


class LibyamlSafeDump:
    """What rosbags' Writer.close uses of ruamel's ``YAML(typ='safe')`` (``default_flow_style``,
    ``dump(data, stream)``), done by PyYAML's libyaml emitter.

    A checkpoint renders metadata.yaml twice; ruamel's pure-Python emitter took ~45 ms a
    time, in the writer thread but holding the GIL the executor thread needs, libyaml ~8 ms.
    Same mapping, same key order (a reader sees the same data; the text differs only in
    line wrapping). rosbags dumps the whole document (metadata.yaml, which the writer
    rewrites from the storage's text right after) and then its ``rosbag2_bagfile_information``
    mapping (the storage's text): the mapping is dumped once, the document is that text
    under its key.
    """

    def __init__(self, typ: str = 'safe') -> None:
        self.typ = typ
        self.default_flow_style: bool | None = False
        self._inner: tuple[object, str] | None = None  # (mapping, its text), the last dumped

    def dump(self, data: object, stream: IO[str]) -> None:
        inner = data.get(_INFO_KEY) if isinstance(data, dict) and len(data) == 1 else None
        if inner is not None:
            _ = stream.write(metadata_yaml_text(self._text(inner).rstrip('\n')))
            return
        _ = stream.write(self._text(data))

    def _text(self, data: object) -> str:
        if self._inner is not None and self._inner[0] is data:
            return self._inner[1]
        text = yaml.dump(data, Dumper=_MetadataDumper, default_flow_style=self.default_flow_style,
                         sort_keys=False, width=2**16)
        self._inner = (data, text)
        return text


_INFO_KEY = 'rosbag2_bagfile_information'
