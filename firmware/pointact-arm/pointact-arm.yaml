# pointact-arm configuration. Every key is optional (defaults shown); unknown keys are errors, and a bad
# value stops pointact-arm at start-up with the file, line and field. runtime/arm/README.md explains
# the executor; the safety section has the same keys and meaning as pointactd's (but chunk_validity_ms, which
# only pointactd sets).

executor:
  rate_hz: 500                 # setpoints per second, 30–1000 (the arm controller's command rate)
  blend: crossfade             # crossfade: a new chunk fades in over blend_window_s | none: takes over at once
  blend_window_s: 0.08         # > 0 and shorter than the watchdog; keep it below pointactd's chunk period
  watchdog_ms: 300             # no chunk (motion or hold) for this long: decelerate to a hold. Also the DDS
                               # deadline and liveliness lease requested on action_chunk: pointactd's
                               # dds.chunk_deadline_ms and dds.liveliness_lease_ms must not exceed it
  max_future_ms: 50            # a chunk stamped further ahead of this machine's clock is refused
  max_speed_mps: 0.5           # setpoint translation speed limit
  max_accel_mps2: 5.0          # setpoint translation acceleration limit, also the stop deceleration
  max_rot_speed_radps: 3.0     # setpoint angular speed limit
  max_rot_accel_radps2: 30.0   # setpoint angular acceleration limit, also the stop deceleration
  gripper_speed_mps: 0.1       # gripper width rate
  max_reference_offset_m: 0.1  # a chunk whose reference pose is further than this from the commanded pose is refused
                               # (stale, or computed for another arm)
  stats_window_s: 600          # seconds of setpoint periods kept for the jitter figures printed at exit

safety:                        # every chunk step is checked on receipt; a chunk that breaks it is refused
  workspace_min_m: [0.10, -0.60, 0.00]   # base frame box for every absolute target T_ref · T_rel_k
  workspace_max_m: [0.90, 0.60, 0.90]
  max_step_translation_m: 0.05 # between consecutive chunk steps (step 0: from the reference pose)
  max_step_rotation_rad: 0.35
  max_speed_mps: 0.5           # the step translation divided by the chunk's dt_s
  max_rot_speed_radps: 3.5
  gripper_min_m: 0.0           # gripper width command range
  gripper_max_m: 0.08

dds:
  domain: 0
  profile: loopback            # loopback | robot | secure (a robot network: needs security) | default | path to a Cyclone XML file (relative: to this file)
  # security:                  # DDS Security (README "DDS Security"; needed by profile secure)
  #   dir: /etc/pointact/security   # the files of pointact-security init (relative: to this file)
  #   role: arm                    # this participant's identity and permissions

output:
  pose_topic: rt/pointact/arm/target_pose     # geometry_msgs/PoseStamped (ROS 2: /pointact/arm/target_pose)
  gripper_topic: rt/pointact/arm/gripper_width  # std_msgs/Float64, metres (ROS 2: /pointact/arm/gripper_width)
  frame_id: base               # header.frame_id of the target pose
