"""argparse types every program shares: numbers in a stated range, seeds, regular files.

Each type refuses a value with ``argparse.ArgumentTypeError``, so argparse answers with its
usage and one line ``prog: error: argument --opt: 'text': allowed ...`` and exit 2, before
the program does any work. A NaN is never in a range (every comparison with it is false),
so a range check written as ``lo <= x <= hi`` refuses it too. Pure: no rclpy.
"""
from __future__ import annotations

import argparse
import math
import stat
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

N = TypeVar('N', int, float)
SEED_MAX = 2**32 - 1  # numpy's SeedSequence and the batch simulator's seeds


def _interval(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool) -> str:
    left = '-inf' if lo is None else f'{lo:g}' if isinstance(lo, float) else str(lo)
    right = 'inf' if hi is None else f'{hi:g}' if isinstance(hi, float) else str(hi)
    return f'{"(" if lo_open or lo is None else "["}{left}, {right}{")" if hi_open or hi is None else "]"}'


def _inside(x: float, lo: float | None, hi: float | None, lo_open: bool, hi_open: bool) -> bool:
    above = lo is None or (x > lo if lo_open else x >= lo)
    below = hi is None or (x < hi if hi_open else x <= hi)
    return math.isfinite(x) and above and below


def _number_in(convert: Callable[[str], N], allowed: str,
               inside: Callable[[float], bool]) -> Callable[[str], N]:
    def parse(text: str) -> N:
        try:
            value = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'{text!r}: allowed {allowed}') from None
        if not inside(value):
            raise argparse.ArgumentTypeError(f'{text!r}: allowed {allowed}')
        return value

    return parse


def int_in(lo: int | None = None, hi: int | None = None, what: str = 'an integer') -> Callable[[str], int]:
    """An argparse type: an integer in [lo, hi] (None: unbounded on that side)."""
    return _number_in(int, f'{what} in {_interval(lo, hi, False, False)}',
                      lambda x: _inside(x, lo, hi, False, False))


def float_in(lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
             hi_open: bool = False, what: str = 'a number') -> Callable[[str], float]:
    """An argparse type: a finite number in the interval (open ends where asked)."""
    return _number_in(float, f'{what} in {_interval(lo, hi, lo_open, hi_open)}',
                      lambda x: _inside(x, lo, hi, lo_open, hi_open))


seed = int_in(0, SEED_MAX, 'a seed, an integer')
positive_int = int_in(1, None, 'an integer')
non_negative_int = int_in(0, None, 'an integer')
positive_float = float_in(0.0, None, lo_open=True)
non_negative_float = float_in(0.0, None)


def significance_level(text: str) -> float:
    """argparse type of --alpha: a number strictly between 0 and 1."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0.0 < value < 1.0:
        raise argparse.ArgumentTypeError(f'{text!r}: allowed a significance level in (0, 1), e.g. 0.05')
    return value


def check_regular_file(path: Path) -> Path:
    """`path` if it names a regular file (or a link to one); ValueError naming it otherwise.

    A directory, a FIFO, a device (/dev/zero) or a socket is refused before anything opens
    it: reading one blocks forever or never ends."""
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        raise ValueError(f'{path}: no such file') from None
    except OSError as error:
        raise ValueError(f'{path}: cannot read: {error.strerror}') from None
    if not stat.S_ISREG(mode):
        kind = ('a directory' if stat.S_ISDIR(mode) else 'a FIFO' if stat.S_ISFIFO(mode)
                else 'a device' if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else 'a socket or other special file')
        raise ValueError(f'{path}: {kind}; allowed a regular file')
    return path


def regular_file(text: str) -> Path:
    """An argparse type: a path naming an existing regular file (see check_regular_file)."""
    try:
        return check_regular_file(Path(text))
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def output_dir(text: str) -> Path:
    """An argparse type: a directory to write into, existing or not, never something else
    (a file, a device) in its place."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f'{text}: not a directory; allowed a directory, '
                                         'existing or new')
    return path
