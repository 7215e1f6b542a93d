"""The standard ROS arguments of a composing program (vehicle, bench), resolved per composed node.

rclpy applies a process's `--ros-args` to every node of the context, and a node's explicit
`parameter_overrides` win over them: a composer that sets its nodes' parameters itself (a
preset, its own options) would silently undo a `--params-file`. So a composer splits them:
remaps, log levels and the rest go to `rclpy.init` as given; parameters (`-p`, `--params-file`)
are resolved here for each composed node by its fully qualified name after the remaps
(`__ns`, `<node>:__node`), as rcl matches params-file keys, and the composer layers them
explicitly in the order it documents. What cannot be applied is refused (RosArgsError, one
line naming the argument), never dropped. No rclpy here.
"""
from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import yaml

from boom_roll_common.param_specs import ParamSpecError, key_matches_node, read_params_doc

# rcl's --ros-args flags: those taking one value, those taking none (rcl/arguments.h).
_WITH_VALUE = frozenset({'-e', '--enclave', '--log-level', '--log-config-file', '--log-file-name'})
_FLAGS = frozenset({f'--{on}-{what}-logs' for on in ('enable', 'disable')
                    for what in ('rosout', 'stdout', 'external-lib')})
_PARAM = frozenset({'-p', '--param'})
_REMAP = frozenset({'-r', '--remap'})
PARAMS_FILE = '--params-file'
# Read outside --ros-args these are user arguments, which no composer takes.
ROS_ONLY = _PARAM | _REMAP | {PARAMS_FILE} | _WITH_VALUE


class RosArgsError(ValueError):
    """A ROS argument the program cannot apply; the message names it and what to do instead."""


@dataclass(frozen=True)
class Remap:
    """One `-r [node:]from:=to` rule."""

    node: str | None
    source: str
    target: str

    @property
    def text(self) -> str:
        return f'{self.node + ":" if self.node else ""}{self.source}:={self.target}'


@dataclass(frozen=True)
class ParamSource:
    """Where a set of parameter values came from: one params-file entry, or one `-p`."""

    origin: str  # 'params file F entry K' or '-p NAME:=VALUE'
    key: str  # the node key it addresses ('/**' for -p: every node, as rcl applies it)
    values: Mapping[str, Any]
    file: str | None = None  # the params file, None for -p


@dataclass(frozen=True)
class RosArgs:
    """The parsed ROS arguments: `rcl_args` for rclpy.init (without the parameters), the
    remaps, and the parameter sources in command-line order (later wins, as in rcl)."""

    rcl_args: tuple[str, ...] = ()
    remaps: tuple[Remap, ...] = ()
    params: tuple[ParamSource, ...] = ()
    files: tuple[str, ...] = ()

    @property
    def namespace(self) -> str:
        """The namespace of every composed node ('/' without `__ns`)."""
        found = [r.target for r in self.remaps if r.source == '__ns' and r.node is None]
        return found[-1] if found else '/'

    def init_args(self) -> list[str]:
        """The arguments for rclpy.init after the program name: ['--ros-args', ...] or []."""
        return ['--ros-args', *self.rcl_args] if self.rcl_args else []


@dataclass(frozen=True)
class NodeParams:
    """One composed node's name after the remaps and the values the ROS arguments give it."""

    fqn: str
    values: dict[str, Any] = field(default_factory=dict)
    origins: dict[str, str] = field(default_factory=dict)  # name -> where its value came from


def split_argv(argv: Sequence[str], prog: str) -> tuple[list[str], list[str]]:
    """(the program's own arguments, the tokens of every `--ros-args ... [--]` block).
    A ROS option outside such a block (`-r __ns:=/x` alone) is refused: say --ros-args."""
    user: list[str] = []
    ros: list[str] = []
    in_ros = False
    for arg in argv:
        if arg == '--ros-args':
            in_ros = True
        elif arg == '--' and in_ros:
            in_ros = False
        elif in_ros:
            ros.append(arg)
        else:
            if arg in ROS_ONLY or arg.startswith(('__ns:=', '__node:=')):
                raise RosArgsError(f'{arg}: a ROS argument outside --ros-args; write '
                                   f'{prog} [options] --ros-args {arg} ...')
            user.append(arg)
    return user, ros


def parse_ros_args(tokens: Sequence[str]) -> RosArgs:
    """Parse the tokens of --ros-args blocks. RosArgsError: an unknown flag, a flag without its
    value, a malformed `-p` or `-r`, a params file that cannot be read."""
    rcl: list[str] = []
    remaps: list[Remap] = []
    params: list[ParamSource] = []
    files: list[str] = []
    i = 0
    while i < len(tokens):
        arg = tokens[i]
        if arg in _FLAGS:
            rcl.append(arg)
            i += 1
            continue
        if arg not in _WITH_VALUE | _PARAM | _REMAP | {PARAMS_FILE}:
            raise RosArgsError(f'--ros-args {arg}: not a ROS argument (known: -p, --params-file, '
                               f'-r, -e, --log-level, --log-config-file, --{{enable,disable}}-*-logs)')
        if i + 1 >= len(tokens):
            raise RosArgsError(f'--ros-args {arg}: needs a value')
        value = tokens[i + 1]
        i += 2
        if arg in _PARAM:
            params.append(_param_assignment(value))
        elif arg == PARAMS_FILE:
            files.append(value)
            params.extend(_params_file(value))
        elif arg in _REMAP:
            remaps.append(_remap(value))
            rcl += [arg, value]
        else:
            rcl += [arg, value]
    return RosArgs(tuple(rcl), tuple(remaps), tuple(params), tuple(files))


def _param_assignment(text: str) -> ParamSource:
    name, sep, raw = text.partition(':=')
    if not sep or not name or ':' in name:
        raise RosArgsError(f'-p {text}: must be NAME:=VALUE (a node-specific -p does not exist in '
                           'ROS 2: key the node in a --params-file)')
    try:
        value = yaml.safe_load(raw) if raw else ''
    except yaml.YAMLError:
        value = raw  # rcl takes what is no YAML as a string
    return ParamSource(f'-p {text}', '/**', {name: value})


def _remap(text: str) -> Remap:
    rule, sep, target = text.partition(':=')
    node, colon, source = rule.rpartition(':')
    if not sep or not source or not target or (colon and not node):
        raise RosArgsError(f'-r {text}: must be [NODE:]FROM:=TO (e.g. __ns:=/sprayer1)')
    return Remap(node or None, source, target)


def _params_file(path: str) -> list[ParamSource]:
    try:
        doc = read_params_doc(path, '--params-file')
    except ParamSpecError as error:
        raise RosArgsError(str(error)) from None
    sources = []
    for key, entry in doc.items():
        if not isinstance(entry, dict) or not isinstance(entry.get('ros__parameters'), dict):
            raise RosArgsError(f'--params-file {path}: entry {key!r} has no "ros__parameters:" mapping')
        sources.append(ParamSource(f'params file {path} entry {key!r}', str(key),
                                   _flatten(entry['ros__parameters']), path))
    return sources


def _flatten(tree: Mapping[Any, Any], prefix: str = '') -> dict[str, Any]:
    """Nested parameter mappings as rcl names them: {'a': {'b': 1}} -> {'a.b': 1}."""
    flat: dict[str, Any] = {}
    for name, value in tree.items():
        if isinstance(value, dict):
            flat.update(_flatten(value, f'{prefix}{name}.'))
        else:
            flat[f'{prefix}{name}'] = value
    return flat


Known = Callable[[str], bool]


@dataclass(frozen=True)
class Composition:
    """What a composer can apply: per node name, which parameters it takes; the parameters the
    composer sets itself (name -> what to use instead); the nodes it cannot configure from ROS
    arguments (name -> what to use instead); whether a namespace or node names may change."""

    nodes: Mapping[str, Known]
    reserved: Mapping[str, str] = field(default_factory=dict)
    unsupported_nodes: Mapping[str, str] = field(default_factory=dict)
    remaps_supported: bool = True
    prog: str = 'vehicle'


def resolve(ros: RosArgs, composition: Composition) -> tuple[dict[str, NodeParams], list[str]]:
    """(per composed node its name and parameter values, notes on params-file entries for no
    node of the program). RosArgsError: a remap or parameter the composition cannot apply."""
    fqns = node_names(ros, composition)
    result = {name: NodeParams(fqn) for name, fqn in fqns.items()}
    notes: list[str] = []
    reached = dict.fromkeys(ros.files, False)
    for source in ros.params:
        addressed = [name for name, fqn in fqns.items() if key_matches_node(source.key, fqn)]
        if not addressed:
            unsupported = [why for name, why in composition.unsupported_nodes.items()
                           if key_matches_node(source.key, _join(ros.namespace, name))]
            if unsupported:
                raise RosArgsError(f'{source.origin}: {unsupported[0]}')
            notes.append(f'{source.origin}: no node of {composition.prog} has this name '
                         f'({", ".join(fqns.values())}); not applied')
            continue
        if source.file is not None:
            reached[source.file] = True
        for name, value in source.values.items():
            _assign(result, composition, source, addressed, name, value)
    for path, hit in reached.items():  # a file that reaches no node would be silently ignored
        if not hit:
            raise RosArgsError(f'--params-file {path}: no entry for any of its '
                               f'nodes ({", ".join(fqns.values())}); key one e.g. /**/controller:')
    return result, notes


def _assign(result: dict[str, NodeParams], composition: Composition, source: ParamSource,
            addressed: list[str], name: str, value: Any) -> None:
    if name in composition.reserved:
        raise RosArgsError(f'{source.origin}: parameter {name!r} is set by '
                           f'{composition.prog} itself: {composition.reserved[name]}')
    taken = [node for node in addressed if composition.nodes[node](name)]
    if not taken:
        raise RosArgsError(f'{source.origin}: {name!r} is no parameter of '
                           f'{", ".join(addressed)}')
    for node in taken:
        result[node].values[name] = value
        result[node].origins[name] = source.origin


def node_names(ros: RosArgs, composition: Composition) -> dict[str, str]:
    """Each composed node's fully qualified name after the remaps. RosArgsError: a remap that
    would give every node one name, move one node out of the shared namespace, or target a
    node the program does not have."""
    names = dict.fromkeys(composition.nodes, '')
    for remap in ros.remaps:
        if not composition.remaps_supported:
            raise RosArgsError(f'-r {remap.text}: not supported: its graph runs in '
                               'a ROS domain of its own with fixed names (--ros-domain)')
        if remap.node is not None and remap.node not in names:
            raise RosArgsError(f'-r {remap.text}: no node {remap.node!r} in '
                               f'{composition.prog} (its nodes: {", ".join(names)})')
        if remap.source in ('__node', '__name'):
            if remap.node is None:
                raise RosArgsError(
                    f'-r {remap.text}: would give all its nodes '
                    f'({", ".join(names)}) one name; rename one: -r controller:__node:={remap.target}')
            names[remap.node] = remap.target
        elif remap.source == '__ns':
            if remap.node is not None:
                raise RosArgsError(f'-r {remap.text}: would move one node away '
                                   f'from the others\' topics; move all: -r __ns:={remap.target}')
            if not remap.target.startswith('/'):
                raise RosArgsError(f'-r {remap.text}: a namespace must be '
                                   f'absolute (-r __ns:=/{remap.target})')
    return {node: _join(ros.namespace, renamed or node) for node, renamed in names.items()}


def _join(namespace: str, name: str) -> str:
    return f'{namespace.rstrip("/")}/{name}'


def known_names(names: Iterable[str], prefixes: Sequence[str] = ()) -> Known:
    """A `Known` of these names and any name under these prefixes ('qos_overrides.')."""
    fixed = frozenset(names)
    return lambda name: name in fixed or name.startswith(tuple(prefixes))
