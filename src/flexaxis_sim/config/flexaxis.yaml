# One parameter file for planner, axis and monitor (`flexaxis launch --params`,
# `ros2 launch flexaxis_sim bench.launch.py`, or `--ros-args --params-file`).
# The paper's X axis: mode 9.8 Hz, damping 0.0132, k_v = 14 1/s, 2 m/s, 4 m/s^2,
# stroke 1000 mm. SI units.
/**:
  ros__parameters:
    joints: [x]
    servo_rate_hz: 1000.0
    pacing: realtime  # or lockstep: faster than real time, deterministic, nothing lost
    kv: 14.0
    kfv: 1.0
    # Several modes of joint x (planner: one filter each, cascaded; axis: the first is the drive train's,
    # the others structural modes of the load carrying `participation` of the tool's motion each):
    # modes.x.frequency_hz: [9.8, 23.0]
    # modes.x.damping_ratio: [0.0132, 0.02]
    # modes.x.participation: [0.3]
    # On a real machine (README, "Deploying on a real machine"), for planner and axis:
    # realtime.scheduling_policy: "fifo"
    # realtime.priority: 50
    # realtime.lock_memory: true
    # realtime.gc: "freeze"

planner:
  ros__parameters:
    law: jerk
    frequency_hz: 9.8
    damping_ratio: 0.0132
    jerk_multiple: 1
    tolerance: 0.05
    insensitivity: 0.3
    max_velocity: [2.0]
    max_acceleration: [4.0]
    max_jerk: [100.0]
    min_position: [0.0]
    max_position: [1.0]
    initial_position: [0.0]
    input: goals  # or stream_forward_command / stream_joint_trajectory (README, "Command streams")
    stream_topic: flexaxis/command_stream
    stream_timeout_s: 0.5
    max_path_deviation: 0.0  # m: a timed path whose shaping deviates more is refused (0 = no limit)
    retune_report_timeout_s: 5.0  # retune apply: a goal from rest waits at most this long for the last move's report

axis:
  ros__parameters:
    model: two_mass
    initial_position: [0.0]
    stiffness_scale: [1.0]
    stiffness_variation: 0.0
    coulomb_friction_n: 0.0
    publish_load: true
    min_position: [0.0]  # the machine's bounds: setpoints beyond the stroke by 10 % of it,
    max_position: [1.0]  # or over twice the limits, are refused
    max_velocity: [2.0]
    max_acceleration: [4.0]

monitor:
  ros__parameters:
    output_dir: runs
    settle_s: 1.5
    band_m: 0.0002
