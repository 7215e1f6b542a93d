# Style estimated on machine 30m: controller_estimated.yaml with the estimator's plant constants and wing trigger of machine_30m.yaml
# (boom_roll_sim.estimator_plant). Generated: do not edit; regenerate with
#   python -m boom_roll_sim.estimator_plant --out src/boom_roll_controller/config
/**/controller:
  ros__parameters:
    # common
    style: estimated
    # trigger
    wing_trigger: true
    wing_triggered_current: 1.0
    wing_hold_time: 0.5
    # skyhook
    skyhook_gain: 0.0
    # estimated
    estimated_gate_angle: 0.02618
    estimated_gate_lookahead: 0.1
    estimated_force_law: true
    estimated_mode_gain: 90000.0
    estimated_terrain_ratio: 0.3
    estimated_mode_cutoff_ratio: 3.0
    estimated_mode_damping_ratio: 4.2
    estimated_lock_ratio: 1.0
    estimated_lock_window: 0.3
    # estimator
    estimator_latency: 0.1
    estimator_model: pendulum
    estimator_boom_inertia: 19007.25
    estimator_pivot_coupling: -630.0
    estimator_gravity_stiffness: 5150.25
    estimator_flex_inertia: 22500.0
    estimator_flex_frequency: 1.0
    estimator_flex_damping_ratio: 0.01
    estimator_centering_stiffness: 25000.0
    estimator_suspension_damping: 5000.0
    estimator_friction: 1200.0
    estimator_friction_breakaway: 6029.0
    estimator_bristle_stiffness: 404400.0
    estimator_bristle_damping: 22560.0
    estimator_stribeck_velocity: 0.005
    estimator_damper_lever_arm: 1.488
    estimator_yield_fraction_0A: 0.7653
    estimator_yield_fraction_2A: 0.907
    estimator_preyield_displacement: 0.002206
    estimator_coil_time_constant: 0.02
    estimator_stop_angle: 0.0436332
    estimator_stop_stiffness: 50000000.0
    estimator_stop_damping: 600000.0
