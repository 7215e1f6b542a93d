"""Hypothesis strategies shared by the fuzz tests: random bytes and mutations of a good file.

Every fuzz test runs derandomized (the same examples on every run, so CI is not flaky), with
few examples (the parsers are fast, the suite stays fast) and no deadline (2 shared cores).
"""
from __future__ import annotations

import itertools
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import yaml
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

FUZZ = settings(max_examples=50, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

_names = itertools.count()

# Values a hand-edited YAML file may hold where another was expected.
scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-10**12, 10**12),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
    st.sampled_from(['', '~', 'yes', 'nan', '-.inf', '0x10', '1e400', '{', '[', '*a', '!!python/none']))
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=3), st.dictionaries(st.text(max_size=6), inner, max_size=3)), max_leaves=6)


def paths_of(doc: Any, prefix: tuple[Any, ...] = ()) -> Iterator[tuple[Any, ...]]:
    """Every key path of a parsed YAML document (mappings and lists)."""
    yield prefix
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from paths_of(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from paths_of(v, (*prefix, i))


def _replace(doc: Any, path: tuple[Any, ...], new: Any, delete: bool) -> Any:
    if not path:
        return new
    head, rest = path[0], path[1:]
    if isinstance(doc, dict):
        out = dict(doc)
        if delete and not rest:
            out.pop(head, None)
        else:
            out[head] = _replace(doc[head], rest, new, delete)
        return out
    out_list = list(doc)
    if delete and not rest:
        del out_list[head]
    else:
        out_list[head] = _replace(doc[head], rest, new, delete)
    return out_list


def _dump(doc: Any) -> bytes:
    return yaml.safe_dump(doc, allow_unicode=True, sort_keys=False).encode('utf-8')


@st.composite
def mutated_yaml(draw: Callable[..., Any], text: str) -> bytes:
    """`text` (a good YAML file) with one value replaced or deleted, a few structural edits at
    once, or a text-level cut/insert."""
    doc = yaml.safe_load(text)
    kind = draw(st.sampled_from(['replace', 'delete', 'several', 'cut', 'insert', 'truncate']))
    paths = list(paths_of(doc))
    if kind in ('replace', 'delete', 'several'):
        for _ in range(draw(st.integers(2, 4)) if kind == 'several' else 1):
            paths = list(paths_of(doc))
            path = draw(st.sampled_from(paths[1:] if len(paths) > 1 else paths))
            doc = _replace(doc, path, draw(values), kind == 'delete' or (kind == 'several' and draw(st.booleans())))
        return _dump(doc)
    data = text.encode('utf-8')
    at = draw(st.integers(0, len(data)))
    if kind == 'cut':
        return data[:at] + data[at + draw(st.integers(1, 40)):]
    if kind == 'insert':
        return data[:at] + draw(st.sampled_from([b':', b'- ', b'\t', b'"', b"'", b'{', b'&x *x', b'\xff\xfe',
                                                 b'\n  bad: [', b'\x00'])) + data[at:]
    return data[:at]


def random_bytes() -> st.SearchStrategy[bytes]:
    return st.one_of(st.binary(max_size=400), st.text(max_size=200).map(lambda s: s.encode('utf-8')))


@contextmanager
def fresh_file(suffix: str, content: bytes) -> Iterator[Path]:
    """A file of its own name per example (loaders that cache by path + mtime see it new)."""
    with tempfile.TemporaryDirectory(prefix='fuzz_') as d:
        path = Path(d) / f'case{next(_names)}{suffix}'
        path.write_bytes(content)
        yield path


def assert_named(error: BaseException, path: Path) -> None:
    """The contract: a ValueError of the package that names the file."""
    assert isinstance(error, ValueError), f'{type(error).__name__}: {error}'
    assert str(path) in str(error) or path.name in str(error), f'{path} not named in: {error}'


