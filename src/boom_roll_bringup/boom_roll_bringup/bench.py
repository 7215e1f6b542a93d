"""The bench as a library: a `BenchConfig` in, one lock-step run of the node graph, a
`BenchResult` out.

    result = run_bench(BenchConfig(scenario='wing_raise', style='wing', duration=4.0))

The graph itself (sim + controller (+ bridge on a virtual CAN bus) (+ recorder) on one
executor in a private context) is in bench_graph; the `bench` command (bench_cli) only turns
argv into configs and prints the results (bench_report). Building a config loads no ROS.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from boom_roll_common.domains import AUTO_DOMAINS, MAX_DOMAIN_ID, DomainError, DomainLease, reserve_domain
from boom_roll_controller.errors import ControllerError
from boom_roll_controller.params import STYLES, ControllerParams, check_value, parse_assignments
from boom_roll_controller.presets import controller_params
from boom_roll_sim.errors import SimError

DEFAULT_SCENARIO = 'sine_3.5deg_4s'
DEFAULT_STYLE = '5'
STORAGES = ('mcap', 'sqlite3')
# ros_domain: 'auto' reserves a free domain of its own (boom_roll_common.domains), 'env'
# ROS_DOMAIN_ID, held with the same lock file as any id (another bench or a test run there is
# refused; a graph that takes no lock, a vehicle, is found by the lock-step guard instead).
ROS_DOMAIN_CHOICES = ('auto', 'env')


class BenchConfigError(ValueError):
    """A BenchConfig field with a value it cannot take; the message names the field."""


@dataclass(frozen=True)
class BenchConfig:
    """One bench run.

    The controller's parameters are `params` as given, or else the `style`'s preset from
    config/ (or `params_file`) with `overrides` (`NAME=VALUE`, as `bench --set`) on top.
    """

    scenario: str = DEFAULT_SCENARIO
    style: str = DEFAULT_STYLE
    params: ControllerParams | None = None
    params_file: Path | None = None
    overrides: tuple[str, ...] = ()
    # (name, value) of controller parameters from --ros-args: over the preset, under `overrides`
    ros_parameters: tuple[tuple[str, Any], ...] = ()
    machine: str = '30m'  # a machine name (30m, 30m_imu, 36m) or a machine YAML path
    seed: int = 0  # noise/terrain seed
    duration: float | None = None  # s of sim time; None: the scenario's own
    bag: Path | None = None  # record the run to this bag directory
    storage: str = 'mcap'
    through_can: bool = False  # close the loop through the bridge on a virtual CAN bus
    realtime: bool = False  # pace sim time by the wall clock instead of lock-step
    ros_domain: str | int = 'auto'  # 'auto', 'env' or a domain id (reserved like 'auto')
    # False: keep only what the metrics read (memory bounded for runs of hours); the result's
    # series is None then.
    keep_series: bool = True

    def __post_init__(self) -> None:
        _check(isinstance(self.scenario, str) and bool(self.scenario), 'scenario', self.scenario,
               'a scenario name (see sim_batch --list)')
        _check(self.style in STYLES, 'style', self.style, 'one of ' + ', '.join(STYLES))
        _check(self.params is None or isinstance(self.params, ControllerParams), 'params',
               self.params, 'a ControllerParams or None')
        if self.params is not None:
            _check(self.params_file is None and not self.overrides and not self.ros_parameters,
                   'params', self.params, 'given alone: not with params_file, overrides or ros_parameters')
            _check(self.params.style == self.style, 'style', self.style,
                   f'the style of params ({self.params.style!r})')
        _check(self.params_file is None or isinstance(self.params_file, Path), 'params_file',
               self.params_file, 'a Path or None')
        _check(isinstance(self.overrides, tuple) and all(isinstance(o, str) for o in self.overrides),
               'overrides', self.overrides, 'a tuple of NAME=VALUE strings')
        try:
            parse_assignments(self.overrides, 'BenchConfig.overrides')
        except ControllerError as error:
            raise BenchConfigError(str(error)) from None
        _check(isinstance(self.ros_parameters, tuple) and all(
            isinstance(p, tuple) and len(p) == 2 and isinstance(p[0], str) for p in self.ros_parameters),
            'ros_parameters', self.ros_parameters, 'a tuple of (name, value) pairs')
        _check(isinstance(self.machine, str) and bool(self.machine), 'machine', self.machine,
               'a machine name (30m, 30m_imu, 36m) or a machine YAML path')
        _check(isinstance(self.seed, int) and not isinstance(self.seed, bool) and self.seed >= 0,
               'seed', self.seed, 'an int >= 0')
        _check(self.duration is None or (isinstance(self.duration, (int, float))
                                         and not isinstance(self.duration, bool)
                                         and math.isfinite(self.duration) and self.duration > 0),
               'duration', self.duration, 'None (the scenario\'s) or a finite number of s > 0')
        _check(self.bag is None or isinstance(self.bag, Path), 'bag', self.bag, 'a Path or None')
        _check(self.storage in STORAGES, 'storage', self.storage, 'one of ' + ', '.join(STORAGES))
        _check(self.ros_domain in ROS_DOMAIN_CHOICES or (
            isinstance(self.ros_domain, int) and not isinstance(self.ros_domain, bool)
            and 0 <= self.ros_domain <= MAX_DOMAIN_ID), 'ros_domain', self.ros_domain,
            f"'auto', 'env' or a domain id in [0, {MAX_DOMAIN_ID}]")
        for name in ('through_can', 'realtime', 'keep_series'):
            _check(isinstance(getattr(self, name), bool), name, getattr(self, name), 'True or False')

    def controller_params(self) -> tuple[ControllerParams, Path | None]:
        """(the controller's parameters, the file they came from; None for `params`).
        ParameterError (a ControllerError) names the parameter or the file."""
        if self.params is not None:
            return self.params, None
        if not self.ros_parameters:
            return controller_params(self.style, self.params_file, list(self.overrides), self.machine)
        params, path = controller_params(self.style, self.params_file, [], self.machine)
        layers = (dict(self.ros_parameters), {name: check_value(name, value, '--set') for name, value
                                              in parse_assignments(self.overrides).items()})
        for layer in layers:
            params = params.replace(**layer)
        return params, path


def _check(ok: bool, name: str, value: Any, rule: str) -> None:
    if not ok:
        raise BenchConfigError(f'BenchConfig.{name} = {value!r}: must be {rule}')


@dataclass(frozen=True)
class BenchResult:
    """What one bench run gave: the study's metrics (SI keys, metrics['interrupted'] = 1.0
    after SIGINT/SIGTERM), sim and wall time (s), and the topics' series (None when the config
    did not keep it)."""

    style: str
    scenario: str
    bag: Path | None
    metrics: dict[str, float]
    sim_seconds: float
    wall_seconds: float
    preset: Path | None = None  # the params file the controller's parameters came from
    series: Any = field(default=None, repr=False)  # boom_roll_sim.metrics.RunSeries
    domain: int | None = None  # the ROS domain the graph ran in
    domain_reserved: bool = False  # True: a domain the bench chose, False: ROS_DOMAIN_ID (both locked)
    start_seconds: float = 0.0  # sim time at the run's start
    failsafe: Any = field(default=None, repr=False)  # boom_roll_common.failsafe_tally.FailsafeTally
    recording_error: str | None = None  # why the recorder stopped before the end
    recorded_until: float | None = None  # sim time (s) of the bag's last message
    asked_seconds: float | None = None  # s of sim time the run was asked for (set when interrupted)

    @property
    def interrupted(self) -> bool:
        return bool(self.metrics.get('interrupted'))

    @property
    def recording_complete(self) -> bool:
        """No bag asked for, or the bag holds the whole run asked for."""
        return self.bag is None or (self.recording_error is None and not self.interrupted)

    @property
    def complete(self) -> bool:
        """The run went to its end and its bag (if any) holds all of it."""
        return self.recording_complete and not self.interrupted

    def loss_summary(self) -> str:
        """'interrupted at 9.74 of 30.00 s sim time' for a run stopped by a signal, else ''."""
        if not self.interrupted:
            return ''
        ran = self.sim_seconds - self.start_seconds
        asked = f' of {self.asked_seconds:.2f}' if self.asked_seconds is not None else ''
        return f'interrupted at {ran:.2f}{asked} s sim time (SIGINT/SIGTERM)'

    def recording_summary(self) -> str:
        """'bag DIR: 10.0 of 20.0 s sim time recorded: <why it stopped>' ('' without a bag); the
        total is the run asked for, so an interrupted run's bag is INCOMPLETE."""
        if self.bag is None:
            return ''
        from boom_roll_bringup.run_summary import recording_line  # rclpy: only after a run

        end, error, until = self.sim_seconds, self.recording_error, self.recorded_until
        if self.interrupted:
            if self.asked_seconds is not None:
                end = self.start_seconds + self.asked_seconds
            error = error or 'the run was interrupted (SIGINT/SIGTERM)'
            until = self.sim_seconds if until is None else until
        return recording_line(self.bag, self.start_seconds, end, error, until, 's sim time')


def run_bench(config: BenchConfig) -> BenchResult:
    """One bench run of `config`, to the end of its scenario or to SIGINT/SIGTERM.
    SimError: the controller's parameters, the scenario, the machine or the bag were refused,
    no ROS domain was free, the graph did not connect, or another graph shares its domain.
    A recorder that stopped early is no exception: `recording_complete` is False then."""
    try:
        params, preset = config.controller_params()
    except ControllerError as error:
        raise SimError(str(error)) from error
    from boom_roll_bringup.bench_graph import run_graph  # rclpy: only when a run starts

    with _domain(config.ros_domain) as lease:
        run = run_graph(config, params, lease.domain_id, preset)
    metrics = dict(run.metrics)
    if run.interrupted:
        metrics['interrupted'] = 1.0
    return BenchResult(style=params.style, scenario=config.scenario, bag=config.bag,
                       metrics=metrics, sim_seconds=run.sim_seconds,
                       wall_seconds=run.wall_seconds, preset=preset, series=run.series,
                       domain=run.domain_id, domain_reserved=config.ros_domain != 'env',
                       start_seconds=run.start_seconds, failsafe=run.failsafe,
                       recording_error=run.recording_error, recorded_until=run.recorded_until,
                       asked_seconds=_asked_seconds(config) if run.interrupted else None)


def _asked_seconds(config: BenchConfig) -> float | None:
    """The s of sim time `config` asks for: its duration, or its scenario's (None if that
    cannot be told any more)."""
    if config.duration is not None:
        return float(config.duration)
    from boom_roll_sim.machine import load_machine
    from boom_roll_sim.scenarios import load_scenario

    try:
        return float(load_scenario(config.scenario, load_machine(config.machine)).duration)
    except (SimError, OSError, ValueError):  # it loaded for the run; a file changed since
        return None


def _domain(choice: str | int) -> DomainLease:
    """The lease of the run's domain: `env`'s ROS_DOMAIN_ID, an id, or the first free of
    AUTO_DOMAINS; SimError naming the domain when another run (a bench, a test) holds it."""
    if choice == 'env':
        raw = os.environ.get('ROS_DOMAIN_ID', '').strip() or '0'
        if not raw.isdigit() or int(raw) > MAX_DOMAIN_ID:
            raise SimError(f'--ros-domain env: ROS_DOMAIN_ID={raw!r} must be an id in [0, {MAX_DOMAIN_ID}]')
        candidates = [int(raw)]
    else:
        candidates = list(AUTO_DOMAINS) if choice == 'auto' else [int(choice)]
    try:
        return reserve_domain(candidates)
    except DomainError as error:
        hint = '' if choice == 'auto' else '; --ros-domain auto takes a free one'
        raise SimError(f'--ros-domain {choice}: {error}{hint}') from None
