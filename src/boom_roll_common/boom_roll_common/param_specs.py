"""Node parameter tables without ROS: one `ParamSpec` per parameter (type, default, range or
choices, unit, meaning), the check of a given value against it, and which entries of a ROS
params file apply to a node.

The ROS edge (boom_roll_common.node_params) turns a spec into a ParameterDescriptor and
declares it; a program's ``--help`` lists the same table. A value ROS would refuse is checked
here first so the refusal names the parameter, the value, the rule, and what to write instead
(ROS takes ``-p rate:=0`` as an integer, which a double parameter refuses).
"""
from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

# Names a node carries that belong to rclpy itself, not to the node's own table.
ROS_OWN_PARAMETERS = ('use_sim_time', 'start_type_description_service')


class ParamSpecError(ValueError):
    """A parameter value or a params file that a node cannot use; the text names it."""


@dataclass(frozen=True)
class ParamSpec:
    """One public parameter of a node: its ROS type, default, allowed range or choices, unit,
    meaning (the controller's, the bridge's and the other nodes' tables)."""

    name: str
    type: type
    default: Any
    min: float | None = None
    max: float | None = None
    unit: str = ''
    description: str = ''
    choices: Sequence[str] = ()
    read_only: bool = False

    def allowed(self) -> str:
        """The allowed values in words, for error messages and --help."""
        unit = f' {self.unit}' if self.unit else ''
        if self.choices:
            return 'one of ' + ', '.join(repr(c) for c in self.choices)
        if self.type is bool:
            return 'true or false'
        if self.type is float and self.min is not None and self.max is not None:
            return f'[{self.min:g}, {self.max:g}]{unit}'
        if self.type is int and self.min is not None and self.max is not None:
            return f'an integer in [{int(self.min)}, {int(self.max)}]{unit}'
        return f'a {self.type.__name__}'

    def help_line(self) -> str:
        """`  name (type, default D, allowed): description` for a program's --help."""
        unit = f' [{self.unit}]' if self.unit else ''
        return (f'  {self.name} ({self.type.__name__}, default {self.default!r}, {self.allowed()}'
                f'{", read-only" if self.read_only else ""}): {self.description}{unit}')

    def problem(self, value: Any) -> str:
        """Why ``value`` does not fit this parameter, in words, or '' when it does."""
        if self.type is bool:
            return '' if isinstance(value, bool) else f'allowed {self.allowed()}'
        if self.type in (int, float):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                return f'allowed {self.allowed()}'
            if self.type is float and isinstance(value, int):
                return (f'an integer where ROS needs a double: write {float(value)!r} '
                        f'(allowed {self.allowed()})')
            if self.type is int and isinstance(value, float):
                return f'a double where ROS needs an integer (allowed {self.allowed()})'
            lo = -math.inf if self.min is None else self.min
            hi = math.inf if self.max is None else self.max
            if not (math.isfinite(value) and lo <= value <= hi):
                return f'allowed {self.allowed()}'
            return ''
        if not isinstance(value, str):
            return f'allowed {self.allowed()}'
        if self.choices and value not in self.choices:
            return f'allowed {self.allowed()}'
        return ''

    def check(self, value: Any) -> Any:
        """``value`` when it fits; ParamSpecError naming the parameter, the value and the rule."""
        why = self.problem(value)
        if why:
            raise ParamSpecError(f'parameter {self.name!r} = {value!r} invalid: {why}')
        return value


def unknown_names(given: Iterable[str], known: Iterable[str], prefixes: Sequence[str] = ()) -> list[str]:
    """The names of ``given`` that are neither ``known`` nor rclpy's own nor under a prefix."""
    names = set(known) | set(ROS_OWN_PARAMETERS)
    return sorted(n for n in given if n not in names and not n.startswith(tuple(prefixes)))


def refuse_unknown(node_name: str, given: Iterable[str], known: Sequence[str],
                   prefixes: Sequence[str] = ()) -> None:
    """ParamSpecError naming the first parameter of ``given`` that node ``node_name`` does not
    declare (rclpy would ignore it silently: a typo must not pass as a setting)."""
    unknown = unknown_names(given, known, prefixes)
    if unknown:
        more = f' (and {", ".join(map(repr, unknown[1:]))})' if len(unknown) > 1 else ''
        raise ParamSpecError(f'unknown parameter {unknown[0]!r}{more}; known: {", ".join(known)} '
                             f'(node {node_name})')


# ------------------------------------------------------------------ ROS params files

def params_files(argv: Sequence[str]) -> list[str]:
    """The `--params-file FILE` arguments inside `--ros-args ... [--]` blocks of argv."""
    files, in_ros, i = [], False, 0
    while i < len(argv):
        arg = argv[i]
        if arg == '--ros-args':
            in_ros = True
        elif arg == '--':
            in_ros = False
        elif in_ros and arg == '--params-file' and i + 1 < len(argv):
            files.append(argv[i + 1])
            i += 1
        i += 1
    return files


def key_matches_node(key: Any, fqn: str) -> bool:
    """True when a ROS params-file key applies to the node with fully qualified name `fqn`
    (`/sprayer1/bridge`), as rcl matches them: a key without a leading `/` is rooted
    (`bridge` is `/bridge` only), `*` is one name token, `/**` any number of them
    (`/**/bridge` is a bridge in any namespace, `/**` every node)."""
    if not isinstance(key, str) or not key:
        return False
    pattern = ''
    for token in key.strip('/').split('/'):
        if token == '**':
            pattern += '(?:/[^/]+)*'
        else:
            pattern += '/' + '[^/]*'.join(re.escape(part) for part in token.split('*'))
    return re.fullmatch(pattern, fqn) is not None


def read_params_doc(path: str | Path, label: str = 'params file') -> dict[Any, Any]:
    """The top-level mapping (node key -> entry) of a ROS params file: the one reader of every
    program and node. ParamSpecError says `label`, the path and why it cannot be used."""
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text(encoding='utf-8'))
    except OSError as e:
        raise ParamSpecError(f'{label} {path}: cannot read it: {e.strerror}') from None
    except UnicodeDecodeError as e:
        raise ParamSpecError(f'{label} {path}: not a UTF-8 text file (byte {e.start})') from None
    except yaml.YAMLError as e:
        raise ParamSpecError(f'{label} {path}: not valid YAML: {e}') from None
    if not isinstance(doc, dict) or not doc:
        raise ParamSpecError(f'{label} {path}: expected a mapping of node names (NODE: '
                             'ros__parameters: ...)')
    return doc


def entries_for_node(path: str | Path, fqn: str) -> tuple[list[str], list[str]]:
    """(the keys of a ROS params file that apply to node `fqn` (see key_matches_node), all its
    keys), in file order. ParamSpecError names the file when it cannot be read."""
    doc = read_params_doc(path)
    return [k for k in doc if key_matches_node(k, fqn)], [str(k) for k in doc]


def check_params_files(files: Sequence[str], fqn: str) -> list[str]:
    """Refuse a params file with no entry for node `fqn` (its values would silently not
    apply); returns `path (entry 'key', ...)` per file, for the node's start-up line."""
    node_name = fqn.rsplit('/', 1)[-1]
    sources = []
    for path in files:
        keys, every_key = entries_for_node(path, fqn)
        if not keys:
            found = ', '.join(map(repr, every_key)) or 'none'
            raise ParamSpecError(
                f'params file {path}: no entry for node {fqn} (keys: {found}); key it '
                f"'/**/{node_name}:' (any namespace) or '{fqn}:'")
        sources.append(f'{path} (entry {", ".join(map(repr, keys))})')
    return sources
