"""Fuzz every program's command line: random argv drawn from the program's own argparse spec
(its options, their choices and defaults, edge numbers, special files, junk), run in-process
through its main(argv) up to the point where it would start its work (that call is replaced
by a stop), asserting: exit 0, 1 or 2 only, never a traceback, and a refusal (2) is one line
naming the program after argparse's usage. Derandomized and bounded: ARGV_FUZZ's 60 examples
per program, the work never runs, an argv that blocks fails after BLOCK_S, the files involved
live in a temporary directory."""
from __future__ import annotations

import argparse
import contextlib
import importlib
import io
import os
import signal
import string
from collections.abc import Callable, Iterator
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tests.fuzz.strategies import FUZZ

from support.refusals import refusal_line

ARGV_FUZZ = settings(FUZZ, max_examples=60,
                     suppress_health_check=[*FUZZ.suppress_health_check,
                                            HealthCheck.function_scoped_fixture])


class Reached(BaseException):
    """The program accepted its argv and called its work (replaced by this stop)."""


def _stop(*_args: Any, **_kwargs: Any) -> Any:
    raise Reached


# program -> (module of its main, the attributes its main calls to start the work)
PROGRAMS: dict[str, tuple[str, tuple[str, ...]]] = {
    'identify': ('boom_roll_sim.identify', ('identify', 'write_machine')),
    'model_card': ('boom_roll_sim.model_card', ('rows',)),
    'sim_batch': ('boom_roll_sim.batch_cli', ('run_batch', 'run_cases')),
    'record': ('boom_roll_recorder.cli', ('_run',)),
    'bench': ('boom_roll_bringup.bench_cli', ('run_bench',)),
    'vehicle': ('boom_roll_bringup.vehicle', ('_run',)),
    'report': ('boom_roll_study.report.cli', ('report_runs', 'report_groups')),
    'validate': ('boom_roll_study.validate', ('validate',)),
    'stationary-test': ('boom_roll_study.stationary', ('run_sim',)),
    'tune': ('boom_roll_study.tuning.cli', ('run_study',)),
    'experiment': ('boom_roll_study.experiments.cli', ('_section',)),
}
# Only names inside the working directory (a temporary one) or the files below: no '/', no '.'.
SAFE_TEXT = st.text(alphabet=string.ascii_letters + string.digits + '-_=,:+ ', max_size=10)
EDGE = ['-1', '0', '1', '2', '0.5', '-0', '1e-9', '1e300', 'nan', 'inf', '-inf', '4294967296',
        '', ' ', 'x', 'x=1', 'x=1:2', 'x=1,2', 'damper_lever_arm=1:2', 'current=0,1',
        'hold_time=99', 'style=5', '5', 'constant', 'wing', '30m', 'all', '/dev/zero']


@pytest.fixture(scope='module')
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    root = tmp_path_factory.mktemp('argv_files')
    (root / 'dir').mkdir()
    (root / 'garbage').write_bytes(b'\x00\xff garbage {[')
    (root / 'params.yaml').write_text('/**/controller:\n  ros__parameters:\n    style: wing\n')
    os.mkfifo(root / 'fifo')
    from boom_roll_controller.params import ControllerParams
    from boom_roll_sim.batch import Case, run_batch
    from boom_roll_study.report.bagio import write_series_bag

    run = run_batch([Case('wing_raise', ControllerParams(), seed=0, duration=1.0)])[0]
    write_series_bag(root / 'bag', run.series)  # a real bag: report and validate get past it
    return {k: str(root / k) for k in ('dir', 'garbage', 'params.yaml', 'fifo', 'missing', 'bag')}


def parser_of(main: Callable[[list[str]], int]) -> argparse.ArgumentParser:
    """The parser `main` builds (caught at its parse_args), whether or not the module exposes it."""
    caught: list[argparse.ArgumentParser] = []
    original = argparse.ArgumentParser.parse_args

    def catch(self: argparse.ArgumentParser, *_a: Any, **_k: Any) -> Any:
        caught.append(self)
        raise Reached

    argparse.ArgumentParser.parse_args = catch  # type: ignore[method-assign]
    try:
        with contextlib.suppress(Reached):
            main([])
    finally:
        argparse.ArgumentParser.parse_args = original  # type: ignore[method-assign]
    assert caught, 'main never parsed its arguments'
    return caught[0]


def _values(action: argparse.Action, paths: list[str]) -> st.SearchStrategy[str]:
    pool = [st.sampled_from(EDGE + paths), SAFE_TEXT]
    if action.choices:
        pool.insert(0, st.sampled_from([str(c) for c in action.choices]))
    if action.default not in (None, False, True, [], argparse.SUPPRESS):
        pool.insert(0, st.just(str(action.default)))
    return st.one_of(*pool)


def _count(nargs: Any) -> tuple[int, int]:
    if nargs is None:
        return 1, 1
    if isinstance(nargs, int):
        return nargs, nargs
    return {'?': (0, 1), '*': (0, 3), '+': (1, 3)}.get(nargs, (1, 1))


def _option(action: argparse.Action, paths: list[str]) -> st.SearchStrategy[list[str]]:
    lo, hi = _count(action.nargs)
    return st.tuples(st.sampled_from(action.option_strings),
                     st.lists(_values(action, paths), min_size=lo, max_size=hi)
                     ).map(lambda t: [t[0], *t[1]])


def argv_of(parser: argparse.ArgumentParser, paths: list[str]) -> st.SearchStrategy[list[str]]:
    """Positionals (by their nargs), up to 4 options, sometimes a stray token at the end."""
    options = [a for a in parser._actions
               if a.option_strings and not isinstance(a, (argparse._HelpAction, argparse._VersionAction))]
    positionals = [a for a in parser._actions if not a.option_strings]
    # a positional is most often a file (report's and validate's bags): the real bag first
    pos = st.tuples(*[st.lists(st.one_of(st.just(paths[-1]), _values(a, paths)),
                               min_size=_count(a.nargs)[0], max_size=_count(a.nargs)[1])
                      for a in positionals])
    opts = st.lists(st.one_of(*[_option(a, paths) for a in options]), max_size=4)
    junk = st.lists(st.sampled_from(['--bogus', '-z', '--', '--ros-args', '-p', 'a:=1']), max_size=1)
    return st.tuples(pos, opts, junk).map(
        lambda t: [v for group in t[0] for v in group] + [v for o in t[1] for v in o] + t[2])


@contextlib.contextmanager
def captured() -> Iterator[tuple[io.StringIO, io.StringIO]]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        yield out, err


class Blocked(BaseException):
    """main(argv) did not reach its work or an answer within BLOCK_S (a FIFO read, say)."""


BLOCK_S = 20.0


@contextlib.contextmanager
def deadline(seconds: float) -> Iterator[None]:
    def expire(_signum: int, _frame: Any) -> None:
        raise Blocked(f'no answer within {seconds:g} s')

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


def run(prog: str, main: Callable[[list[str]], int], argv: list[str]) -> tuple[int | None, str]:
    """(exit code, stderr) of main(argv); None as the code when it reached its work."""
    with captured() as (_, err), deadline(BLOCK_S):
        try:
            code = main(argv)
        except Reached:
            return None, err.getvalue()
        except SystemExit as stop:  # as the interpreter exits: a message is status 1
            if stop.code is None or isinstance(stop.code, int):
                return stop.code or 0, err.getvalue()
            return 1, err.getvalue() + f'{stop.code}\n'
    return code, err.getvalue()


@pytest.mark.parametrize('prog', sorted(PROGRAMS))
def test_random_argv_exits_0_1_or_2_and_a_refusal_is_one_line(prog, files, tmp_path, monkeypatch):
    module_name, work = PROGRAMS[prog]
    module = importlib.import_module(module_name)
    for name in work:
        if hasattr(module, name):
            monkeypatch.setattr(module, name, _stop)
    monkeypatch.chdir(tmp_path)  # default outputs (caches, bags, report dirs) land here
    parser = parser_of(module.main)
    seen: dict[int | None, int] = {}

    @ARGV_FUZZ
    @given(argv=argv_of(parser, list(files.values())))
    def check(argv: list[str]) -> None:
        code, err = run(prog, module.main, argv)
        seen[code] = seen.get(code, 0) + 1
        assert code in (None, 0, 1, 2), (argv, code, err[-2000:])
        assert 'Traceback' not in err, (argv, err[-3000:])
        if code == 2:
            refusal_line(prog, err)

    check()
    assert seen.get(2), f'{prog}: no argv was refused: {seen}'  # the strategy reaches the checks


@pytest.mark.parametrize('prog', sorted(PROGRAMS))
def test_help_answers_and_exits_0(prog):
    module = importlib.import_module(PROGRAMS[prog][0])
    code, _ = run(prog, module.main, ['--help'])
    assert code == 0
