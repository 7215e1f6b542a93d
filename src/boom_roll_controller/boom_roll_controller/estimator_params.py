"""The estimator's parameter group ('estimator'): the lag-compensating estimator of style
'estimated' (estimator.py) and the roll-plane model of `estimator_model: pendulum`
(pendulum_estimator.py).

The model's plant constants default to the 30 m machine's, rounded; a machine's own come from
its machine file through boom_roll_sim.estimator_plant, and the generated presets
controller_estimated_<machine>.yaml carry them (tests/sim/test_estimator_plant.py checks both).
"""
from __future__ import annotations

from .param_spec import ParamSpec

ESTIMATOR_TRACKS = ('boom', 'chassis')
ESTIMATOR_MODELS = ('kinematic', 'pendulum')

ESTIMATOR_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('estimator_track', str, 'boom', choices=ESTIMATOR_TRACKS,
              description="style 'estimated': the angle the Kalman filter tracks from the late GPS "
              "(plus the pot at the measurement instant): 'boom' (angle to ground) or 'chassis'"),
    ParamSpec('estimator_latency', float, 0.1, 0.0, 0.5, 's',
              "style 'estimated': age of the chassis roll value at its stamp (the machine's "
              'gps_latency)'),
    ParamSpec('estimator_process_noise', float, 2.0, 1e-4, 1e4, 'rad^2/s^5',
              "style 'estimated': white-jerk density of the tracked angle's constant-acceleration "
              'model (higher: faster, noisier)'),
    ParamSpec('estimator_meas_noise', float, 5e-4, 1e-5, 0.05, 'rad',
              "style 'estimated': StDev of the tracked-angle measurement (GPS roll + pot)"),
    ParamSpec('estimator_pot_bandwidth', float, 60.0, 1.0, 500.0, 'rad/s',
              "style 'estimated': bandwidth of the pot's alpha-beta tracker (relative roll and rate)"),
    ParamSpec('estimator_model', str, 'kinematic', choices=ESTIMATOR_MODELS,
              description="style 'estimated': 'kinematic' (constant-acceleration Kalman filter of "
              "the tracked angle) or 'pendulum' (Kalman filter of a roll-plane boom model driven by "
              "the pot's suspension torque and the damper command; tracks the boom's angle to "
              'ground; docs/estimator_model.md)'),
    ParamSpec('estimator_boom_inertia', float, 19007.0, 1000.0, 200000.0, 'kg*m^2',
              "estimator_model pendulum: rigid boom's roll inertia about the pivot, wings level, flex modal "
              'masses excluded'),
    ParamSpec('estimator_pivot_coupling', float, -630.0, -10000.0, 10000.0, 'kg*m^2',
              'estimator_model pendulum: boom mass x pivot height x CG height above the pivot; couples '
              'the chassis roll acceleration'),
    ParamSpec('estimator_gravity_stiffness', float, 5150.0, 0.0, 100000.0, 'N*m/rad',
              'estimator_model pendulum: pendulum stiffness of the boom on its absolute angle, m_b g d'),
    ParamSpec('estimator_flex_inertia', float, 22500.0, 0.0, 200000.0, 'kg*m^2',
              'estimator_model pendulum: antisymmetric wing flex modal inertia about the pivot, 2 m_q L_q^2; '
              '0 = rigid wings'),
    ParamSpec('estimator_flex_frequency', float, 1.0, 0.2, 10.0, 'Hz',
              "estimator_model pendulum: wings' first bending mode, clamped"),
    ParamSpec('estimator_flex_damping_ratio', float, 0.01, 0.0, 1.0, '1',
              "estimator_model pendulum: its damping ratio"),
    ParamSpec('estimator_centering_stiffness', float, 25000.0, 0.0, 10000000.0, 'N*m/rad',
              "estimator_model pendulum: centring spring on the relative roll"),
    ParamSpec('estimator_suspension_damping', float, 5000.0, 0.0, 1000000.0, 'N*m*s/rad',
              'estimator_model pendulum: viscous suspension damping on the relative rate'),
    ParamSpec('estimator_friction', float, 1200.0, 0.0, 20000.0, 'N*m',
              'estimator_model pendulum: LuGre sliding friction torque of the suspension'),
    ParamSpec('estimator_friction_breakaway', float, 6029.0, 0.0, 20000.0, 'N*m',
              "estimator_model pendulum: LuGre breakaway torque"),
    ParamSpec('estimator_bristle_stiffness', float, 404400.0, 1000.0, 100000000.0, 'N*m/rad',
              "estimator_model pendulum: LuGre bristle stiffness sigma0"),
    ParamSpec('estimator_bristle_damping', float, 22560.0, 0.0, 1000000.0, 'N*m*s/rad',
              "estimator_model pendulum: LuGre bristle damping sigma1"),
    ParamSpec('estimator_stribeck_velocity', float, 0.005, 0.0001, 1.0, 'rad/s',
              "estimator_model pendulum: LuGre Stribeck relative rate"),
    ParamSpec('estimator_damper_lever_arm', float, 1.488, 0.1, 3.0, 'm',
              "estimator_model pendulum: damper velocity per relative roll rate"),
    ParamSpec('estimator_yield_fraction_0A', float, 0.7653, 0.0, 1.0, '1',
              'estimator_model pendulum: MR yield share of the table force at 0 A; '
              '0 = linear damper'),
    ParamSpec('estimator_yield_fraction_2A', float, 0.907, 0.0, 1.0, '1',
              "estimator_model pendulum: MR yield share at 2 A"),
    ParamSpec('estimator_preyield_displacement', float, 0.002206, 1e-05, 0.05, 'm',
              'estimator_model pendulum: Bouc-Wen pre-yield stroke of the damper'),
    ParamSpec('estimator_coil_time_constant', float, 0.02, 0.0, 1.0, 's',
              "estimator_model pendulum: coil current lag behind the command"),
    ParamSpec('estimator_stop_angle', float, 0.0436332, 0.005, 0.2, 'rad',
              "estimator_model pendulum: roll stops at +- this relative roll"),
    ParamSpec('estimator_stop_stiffness', float, 50000000.0, 0.0, 1000000000.0, 'N*m/rad',
              "estimator_model pendulum: roll stop stiffness"),
    ParamSpec('estimator_stop_damping', float, 600000.0, 0.0, 100000000.0, 'N*m*s/rad',
              "estimator_model pendulum: roll stop damping in contact"),
    ParamSpec('estimator_model_noise', float, 0.01, 0.0001, 10000.0, 'rad^2/s^5',
              "estimator_model pendulum: density of the rate of the model's unmodelled angular acceleration (a "
              'random-walk state)'),
    ParamSpec('estimator_flex_noise', float, 0.003, 0.0, 1e4, 'rad^2/s^3',
              "estimator_model pendulum: density of a white angular acceleration on the flex mode "
              '(lets the GPS correct a flex frequency or damping the model has wrong); 0 = none'),
    ParamSpec('estimator_pot_bandwidth_model', float, 200.0, 1.0, 1000.0, 'rad/s',
              "estimator_model pendulum: bandwidth of its own pot tracker (the relative roll and rate "
              'of the torque model and of the chassis rate: lag costs more there than noise)'),
)
