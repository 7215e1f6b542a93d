"""Message types of a bag, read from the installed interface definitions (no rclpy here).

The recorder stores each message as the CDR bytes it received; a bag reader still needs each
type's definition and its RIHS01 hash. Both come from the ``.msg`` files that the interface
packages install under ``share/<package>/msg/``, found through the ament index, so the bag
always describes the interfaces this machine was built with (never a hand-copied list).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, TypesysError, get_types_from_msg, get_typestore

from boom_roll_recorder.errors import TypeNotFoundError

if TYPE_CHECKING:
    from collections.abc import Iterable

    from rosbags.interfaces.typing import FieldDesc, Typesdict
    from rosbags.typesys.store import Typestore

# The project's interfaces and what they reference, plus /clock and the bridge's raw CAN
# frames: always registered, so a bag of the bench or the vehicle never depends on which
# topics happened to appear.
DEFAULT_PACKAGES: tuple[str, ...] = (
    'boom_roll_msgs',
    'can_msgs',
    'std_msgs',
    'builtin_interfaces',
    'diagnostic_msgs',
    'rosgraph_msgs',
)

HEADER_TYPE = 'std_msgs/msg/Header'
_MSGTYPE = re.compile(r'^([A-Za-z][A-Za-z0-9_]*)/(?:(msg)/)?([A-Za-z][A-Za-z0-9_]*)$')


def split_msgtype(msgtype: str) -> tuple[str, str]:
    """``'pkg/msg/Type'`` (or ``'pkg/Type'``) -> ``('pkg', 'Type')``."""
    match = _MSGTYPE.match(msgtype)
    if match is None:
        raise TypeNotFoundError(
            f'message type {msgtype!r}: expected <package>/msg/<Type> (only .msg interfaces '
            'can be recorded)'
        )
    return match.group(1), match.group(3)


def normalize_msgtype(msgtype: str) -> str:
    """The rosbag2 spelling ``pkg/msg/Type`` of ``pkg/Type`` or ``pkg/msg/Type``."""
    package, name = split_msgtype(msgtype)
    return f'{package}/msg/{name}'


def interface_file(msgtype: str, suffix: str = '.msg') -> Path:
    """The installed ``share/<pkg>/msg/<Type><suffix>`` of `msgtype`."""
    package, name = split_msgtype(msgtype)
    try:
        share = Path(get_package_share_directory(package))
    except PackageNotFoundError:
        raise TypeNotFoundError(
            f'message type {msgtype!r}: package {package!r} is not in the ament index '
            '(AMENT_PREFIX_PATH); source its install tree'
        ) from None
    path = share / 'msg' / f'{name}{suffix}'
    if not path.is_file():
        raise TypeNotFoundError(f'message type {msgtype!r}: {path} does not exist')
    return path


@dataclass(frozen=True)
class TypeDefinition:
    """What a bag stores about one message type."""

    msgtype: str  # pkg/msg/Type
    msgdef: str  # the ros2msg definition text, dependencies appended (rosbag2 layout)
    rihs01: str  # RIHS01_<sha256> type description hash
    has_header: bool  # first field is std_msgs/Header (its stamp can be the log time)


def _rosidl_base(desc: FieldDesc) -> FieldDesc:
    """rosidl reads a .msg ``char`` as ``uint8``; rosbags' .msg parser keeps ``char``."""
    if desc[0] in (Nodetype.ARRAY, Nodetype.SEQUENCE):
        return (desc[0], (_rosidl_base(desc[1][0]), desc[1][1]))  # type: ignore[return-value]
    if desc[0] == Nodetype.BASE and desc[1][0] == 'char':
        return (Nodetype.BASE, ('uint8', desc[1][1]))  # type: ignore[return-value]
    return desc


def _as_rosidl(types: Typesdict) -> Typesdict:
    """`types` with the .msg -> IDL mapping rosidl applies, so RIHS01 hashes match its own."""
    return {
        name: (
            [(c, 'uint8' if t == 'char' else t, v) for c, t, v in consts],
            [(f, _rosidl_base(desc)) for f, desc in fields],
        )
        for name, (consts, fields) in types.items()
    }


def _referenced_types(fields: Iterable[tuple[str, FieldDesc]]) -> list[str]:
    names: list[str] = []
    for _, desc in fields:
        # Arrays and sequences wrap the element description one level deeper.
        inner = desc[1][0] if desc[0] in (Nodetype.ARRAY, Nodetype.SEQUENCE) else desc
        if inner[0] == Nodetype.NAME:
            names.append(str(inner[1]))
    return names


class MessageTypes:
    """A rosbags typestore filled from installed ``.msg`` files, types added on demand.

    Not thread-safe: use it from one thread (the recorder's executor thread).
    """

    def __init__(self, packages: Iterable[str] = DEFAULT_PACKAGES) -> None:
        self.typestore: Typestore = get_typestore(Stores.EMPTY)
        self._definitions: dict[str, TypeDefinition] = {}
        for package in packages:
            self.add_package(package)

    def add_package(self, package: str) -> list[str]:
        """Register every ``.msg`` type `package` installs; returns their names."""
        try:
            msg_dir = Path(get_package_share_directory(package)) / 'msg'
        except PackageNotFoundError:
            raise TypeNotFoundError(
                f'interface package {package!r} is not in the ament index (AMENT_PREFIX_PATH)'
            ) from None
        names = [f'{package}/msg/{path.stem}' for path in sorted(msg_dir.glob('*.msg'))]
        if not names:
            raise TypeNotFoundError(f'interface package {package!r}: no .msg files in {msg_dir}')
        for name in names:
            self.add(name)
        return names

    def add(self, msgtype: str) -> str:
        """Register `msgtype` and every type it references; returns its pkg/msg/Type name."""
        msgtype = normalize_msgtype(msgtype)
        known = self.typestore.fielddefs
        parsed: Typesdict = {}
        pending = [msgtype]
        while pending:
            name = pending.pop()
            if name in known or name in parsed:
                continue
            path = interface_file(name)
            try:
                types = _as_rosidl(get_types_from_msg(path.read_text(encoding='utf-8'), name))
            except (OSError, TypesysError) as err:
                raise TypeNotFoundError(f'{path}: cannot parse {name!r}: {err}') from None
            parsed.update(types)
            pending.extend(_referenced_types(types[name][1]))
        if parsed:
            try:
                self.typestore.register(parsed)
            except TypesysError as err:
                raise TypeNotFoundError(f'message type {msgtype!r}: {err}') from None
        return msgtype

    def deserialize(self, raw: bytes | memoryview, msgtype: str) -> object:
        """One CDR message of `msgtype`, registering the type first (a bag's /rosout, a
        lifecycle transition event: whatever an interface package installs)."""
        return self.typestore.deserialize_cdr(raw, self.add(msgtype))

    def __contains__(self, msgtype: object) -> bool:
        if not isinstance(msgtype, str):
            return False
        try:
            return normalize_msgtype(msgtype) in self.typestore.fielddefs
        except TypeNotFoundError:
            return False

    @property
    def names(self) -> list[str]:
        """Every registered type, sorted."""
        return sorted(self.typestore.fielddefs)

    def definition(self, msgtype: str) -> TypeDefinition:
        """Definition text and RIHS01 hash of `msgtype`, registering it first if needed."""
        msgtype = self.add(msgtype)
        if (cached := self._definitions.get(msgtype)) is not None:
            return cached
        msgdef, _ = self.typestore.generate_msgdef(msgtype, ros_version=2)
        fields = self.typestore.fielddefs[msgtype][1]
        has_header = bool(fields) and _referenced_types(fields[:1]) == [HEADER_TYPE] and (
            fields[0][1][0] == Nodetype.NAME
        )
        definition = TypeDefinition(
            msgtype=msgtype,
            msgdef=msgdef,
            rihs01=self.typestore.hash_rihs01(msgtype),
            has_header=has_header,
        )
        self._definitions[msgtype] = definition
        return definition
