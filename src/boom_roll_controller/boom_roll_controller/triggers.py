"""Trigger events of the study's styles as pure functions of filtered signals (arrays (n,)).

Sign conventions (boom_roll_msgs): positive roll lowers the right side; boom roll is relative
to the chassis with the same sign, so boom rate to ground = chassis rate + boom relative rate.
A NaN anywhere in a case's inputs makes every comparison false: no event, never a spurious one.
"""
from __future__ import annotations

import numpy as np
import numpy.typing as npt

F = npt.NDArray[np.float64]
B = npt.NDArray[np.bool_]


def chassis_moving(chassis_rate: F, deadband: F) -> B:
    """The dead band of every chassis style: |chassis roll rate| > deadband (rad/s)."""
    return np.abs(chassis_rate) > deadband


def chassis_direction(chassis_rate: F, deadband: F) -> npt.NDArray[np.int8]:
    """+1 / -1 while the chassis rolls faster than the dead band, 0 inside it (or NaN)."""
    d = np.where(chassis_moving(chassis_rate, deadband), np.sign(chassis_rate), 0.0)
    return d.astype(np.int8)


def style2_event(direction: npt.NDArray[np.int8], last_direction: npt.NDArray[np.int8]) -> B:
    """Style 2: the chassis roll changed direction since the last tick it was moving.

    `last_direction` is the direction of the last tick outside the dead band (0 = none yet);
    the event lasts the one tick at which the new direction is first seen.
    """
    event: B = (direction != 0) & (last_direction != 0) & (direction != last_direction)
    return event


def style3_event(chassis_rate: F, boom_rel_rate: F, deadband: F) -> B:
    """Style 3: chassis roll and boom roll (relative to the chassis) move in opposite directions."""
    return chassis_moving(chassis_rate, deadband) & (chassis_rate * boom_rel_rate < 0.0)


def style4_event(chassis_angle: F, boom_rel_angle: F, chassis_rate: F, deadband: F) -> B:
    """Style 4: |boom angle to ground| > |chassis angle| (boom tilted further than the chassis)."""
    # Annotated: numpy 1.26's stubs (Ubuntu 24.04) type this comparison as Any, 2.x's as bool.
    tilted: B = np.abs(chassis_angle + boom_rel_angle) > np.abs(chassis_angle)
    return chassis_moving(chassis_rate, deadband) & tilted


def style5_event(chassis_rate: F, boom_ground_rate: F, deadband: F) -> B:
    """Style 5: |boom roll rate to ground| > |chassis roll rate|, outside the dead band.

    Magnitudes, either sign: the boom rolls faster than the chassis, whether it overshoots in
    the chassis' direction or keeps rolling against a chassis that has reversed. In both cases
    the relative rate has the sign of the boom's motion to ground, so damping brakes the boom.
    """
    return chassis_moving(chassis_rate, deadband) & (np.abs(boom_ground_rate) > np.abs(chassis_rate))


def style6_event(chassis_rate: F, left_error: F, right_error: F, deadband: F) -> B:
    """Style 6: the chassis' current roll direction reduces the boom height error.

    Errors are height - target (m) at the left and right sensors. Positive chassis roll lowers
    the right side; more damping makes the boom follow it, lowering the right wing and raising
    the left, which helps when the right is too high relative to the left:
    chassis_rate * (right_error - left_error) > 0. Missing heights (NaN): no event.
    """
    return chassis_moving(chassis_rate, deadband) & (chassis_rate * (right_error - left_error) > 0.0)


def wing_event(left_rate: F, right_rate: F, threshold: F) -> B:
    """Wing trigger: either wing cylinder extends or retracts faster than `threshold` (m/s)."""
    return (np.abs(left_rate) > threshold) | (np.abs(right_rate) > threshold)


def skyhook_rate(v_ground: F, v_rel: F, rate_min: F, rate_max: F, gain: F, onoff: B) -> F:
    """Semi-active skyhook damping rate (N*s/m) from boom rate to ground and relative rate.

    The damper can only resist relative motion; it acts like a damper to the sky when the
    boom's motion to ground and the relative motion agree (v_ground * v_rel > 0). On/off: the
    maximum rate then, else the minimum. Continuous: gain * v_ground / v_rel (the rate whose
    force equals the sky damper's), clipped to [rate_min, rate_max]. NaN -> rate_min.
    """
    agree = v_ground * v_rel > 0.0
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        ratio = gain * v_ground / v_rel
    cont = np.clip(np.where(np.isfinite(ratio), ratio, rate_max), rate_min, rate_max)
    raised = np.where(onoff, rate_max, cont)
    return np.where(agree, raised, rate_min)
