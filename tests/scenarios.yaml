# Every registered scenario's config: its defaults, and one of everything (a nested dataclass, a list, a
# bool, a choice, an int, a float, an optional value) set away from them. tests/test_config.py loads each
# on the defaults, validates, dumps the minimal diff, loads that back and checks it is the same config.
admittance_contact_loop:
  defaults: {}
  everything: {mass: 12.0, damping: 1.5e4, stiffness: 100.0, period: 2.0e-4, duration: 0.5}
calibration_pose:
  defaults: {}
  everything:
    station: {mount: spoke_plate, friction_enabled: false, drive: {motor_torque_noise: 0.0}}
    q: [0.1, 0.5, -0.2, 0.0, 0.3, 0.0]
    payload_mass: 3.0
    approach: -1.0
    sensor: !SpokePlateSource {bridges: {seed: 5}, stuck_samples: 20}
estimation:
  defaults: {}
  everything:
    station: {mount: load_cells, friction_enabled: false}
    motion: fast
    compensation: linear
    ee_wrench: [0.0, 0.0, 0.0, 10.0, -5.0, -20.0]
    model_mass_error: 0.03
    model_seed: 7
hold:
  defaults: {}
  everything:
    station: {arm: puma560, mount: six_axis, q0: [0.3, 0.5, -0.4, 0.2, 0.6, 0.1], tool: {mass: 2.0}}
    kd_scale: 2.0
    stop_on_saturation: false
insertion:
  defaults: {}
  everything:
    station: {mount: spoke_plate}
    toolholder: {clearance: 2.0e-4, friction: 0.3}
    sensor: !SpokePlateSource {bridges: {seed: 3, channel: {noise_density: 1.0e-8}}}
    dx: 5.0e-4
    dtheta: 0.002
    holder_position: [0.7, 0.05, 0.25]
    admittance: {joint_kp: [1.0e5, 1.0e5, 5.0e4, 5.0e3, 5.0e3, 1.5e3]}
    log_period: 8.0e-4
press_loop:
  defaults: {}
  everything:
    compliance_matrix: [[3.0e-5, 0.0], [0.0, 3.0e-6]]
    C_hat_matrix: [[2.5e-5, 0.0], [0.0, 2.0e-6]]
    position_loop: first_order
    lag: 1
    contact_pose: [0.0, 0.0]
    force_desired: [5.0, 40.0]
    start_force: [0.0, 10.0]
single_joint:
  defaults: {}
  everything: {controller: bsc, bsc_ki: 300.0, bsc_feedforward: false, period: 1.0e-3, plant_time_step: 1.0e-3, kd: 3.0}
static:
  defaults: {}
  everything:
    station: {arm: tx90l, mount: {cell_depth: 0.06}, elastic_joints: {enabled: true}}  # mount: the default load cells, changed
    kp_scale: 1.5
    settle_time: 2.0
stiff_contact:
  defaults: {}
  everything:
    station: {elastic_joints: {enabled: true}}
    ratio: 5.0
    lag: 1
    joint_kd: [200.0, 200.0, 150.0, 30.0, 30.0, 10.0]
    joint_ki: [1.0e5, 1.0e5, 5.0e4, 5.0e3, 5.0e3, 1.0e3]
    tcp_xy: [0.6, 0.1]
    limit: [2.0, 120.0]
tool_change:
  defaults: {}
  everything:
    insertion: {sensor: load_cells, dx: 0.0, toolholder: {opening: cone, contact: hydroelastic},
                station: {contact_model: hydroelastic}}
    dx: 8.0e-4
    stop_after: 6
    cache: false
tracking:
  defaults: {}
  everything:
    station: {friction_scale: 2.0}
    task: payload
    controller: pid
    family: !ElectricFamily
      pid_ki_factor: 0.5
      bsc_ki: 400.0
      payload_joint: 3
      encoder_resolution: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      bsc_pose_correction: true
  hydraulic:
    station: {arm: titan2, q0: [0.0, -0.5, 1.0, -0.5, 0.0, 0.0]}
    task: circle
    controller: pi
    bsc_feedforward: false
    kick: 0.001
    noise_seed: 4
    family: !HydraulicFamily
      hydraulics: {deadband: 0.01}
      duration: 30.0
      circle_rpm: 0.2
      kp: 30000.0
      ki: 5.0e5
      hold_kv: 12.0
# The studies.
insertion_envelope:
  defaults: {}
  everything:
    sensors: [none, load_cells]
    axes: [lateral]
    lateral: [3.0e-4, 2.0e-3]
    samples: 2
    cycles: 10
    chain: ideal
    rel_tol: 0.2
    seed: 3
    overrides: ["toolholder.friction=0.3"]
    execution: {executor: dask, scheduler: "tcp://127.0.0.1:8786"}
insertion_sensitivity:
  defaults: {}
  everything:
    parameters: [clearance]
    factors: [0.5, 1.0]
    sensors: [none]
    axis: tilt
    outside: 0.05
    samples: 1
    rel_tol: 0.2
    seed: 2
    execution: {workers: 1}
calibration_run:
  defaults: {}
  everything:
    sensor: spoke_plate
    seed: 2
    q1_deg: [-90.0, 0.0]
    payloads: [0.0, 2.5]
    noise: false
    motor_torque_noise: 1.0e-3
    short: true
    execution: {executor: dask, workers: 2}
icub_study:
  defaults: {}
  everything:
    push_duration: 5.0
    payload: 0.5
    elbow_speeds_deg_s: [90.0]
    calibration_poses: 4
    seed: 3
    execution: {workers: 1}
    attribute: true
titan2_tables:
  defaults: {}
  everything:
    scenario: {kp: 3617.52, ki: 37507.8, bsc_ki: 14.086, duration: 10.0}
    tasks: [small_triangle]
    controllers: [bsc]
mount_design:
  defaults: {}
  everything:
    arm: puma560
    mount: !SpokePlateMountConfig {thickness: 0.01, spoke_width: 0.04}
    sensor: !SpokePlateSource {bridges: {gauge_factor: 3.0, channel: {noise_density: 2.0e-8}}}
    load_cases: [{name: heavy, f_z: 2000.0, M_x: 900.0}]
    yield_strength: 2.35e8
    safety_factor: 2.0
    stress_concentration: 1.3
    insertion: false
    insertion_dx: 1.0e-3
    dynamic: false
    notch_quality: 2.0
base_sensor_design:
  defaults: {}
  everything:
    design: {mount: load_cells, sensor: load_cells, insertion: false}
    grid: {b_B: [0.25, 0.35], rated_force: [2942.0, 4413.0]}
    seed: 4
    references: false
    execution: {workers: 1}
arm_limits:
  defaults: {}
  everything:
    bracket: [3.0, 150.0]
    rel_tol: 1.0e-2
    margin: 0.1
pressing_identification:
  defaults: {}
  everything:
    tcp_x: [0.6, 0.8]
    depths: [1.0e-4, 2.0e-4, 3.0e-4]
    step_time: 0.5
    average_time: 0.04
    joints: [2]
