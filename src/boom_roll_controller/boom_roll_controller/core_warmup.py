"""Load the controller core's compiled kernels before its first sample arrives.

numba compiles (or loads from its cache) each kernel of the controller core on its first
call with a given set of argument types, importing numba and scipy on the way: 0.3 s on a
quiet machine, 1.3 s and more on a loaded one. Left to the first sample, all of it falls in
the controller node's first sample callback, on the executor thread every node of a composed
graph shares: a replay kept going meanwhile, so its frames came out of the bridge in one burst
deeper than the subscribers' queues. The controller node therefore warms up when it is
configured, before its subscriptions exist: a throwaway core, fed samples of each kind as the
node feeds them (plain floats, the message's arrays) and ticked, runs every kernel its
parameters use first. No rclpy here.
"""
from __future__ import annotations

import math

import numpy as np

from boom_roll_common.samples import BoomSample, ChassisSample, ChassisSource, HeightsSample

SECONDS = 0.5  # of made-up input: every filter and estimator past its start-up


def warm_up(params: object, seconds: float = SECONDS) -> None:
    """Feed a new `Controller(params)` `seconds` of level, still input (boom 100 Hz, chassis
    10 Hz, heights 20 Hz) and tick it at its control rate; its output is thrown away."""
    from boom_roll_controller.core import Controller

    ctl = Controller(params)
    names = tuple(dict.fromkeys((getattr(params, 'left_sensor', 'L2'), getattr(params, 'right_sensor', 'R2'))))
    positions = np.linspace(15.0, -15.0, len(names)) if len(names) > 1 else np.zeros(1)
    heights = np.ones(len(names))
    period = ctl.control_period
    for k in range(1, int(round(seconds * 100)) + 1):
        t = k * 0.01
        ctl.on_boom(BoomSample(t, 0.0, math.nan, 0.5, math.nan, 0.5, math.nan, True, True))
        if k % 10 == 0:
            ctl.on_chassis(ChassisSample(t, 0.0, math.nan, 0.0, 0.0, 0.0, ChassisSource.GPS, True))
        if k % 5 == 0:
            ctl.on_heights(HeightsSample(t, names, positions, heights, np.ones(len(names), dtype=bool), 1.0))
        if k % max(1, int(round(period / 0.01))) == 0:
            ctl.step(t)
