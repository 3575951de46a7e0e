# pointactd configuration. Every key is listed here with its default; only model.path and calibration
# are required. Unknown keys are errors (a typo never silently becomes a default). Relative paths are
# resolved against this file's folder. Check a config without running: pointactd --config FILE --check

model:
  path: model.safetensors      # pointact device model (pointact-convert convert ...); required
  precision: int8              # int8 (W8A8 + int8 weight-only AdaLN) | fp32
  threads: 2                   # kernel threads, counting the control thread
  max_vl_tokens: 256           # capacity for VL tokens per sample (1..256, the VlFeatures bound)
  max_prefix_tokens: 816       # pi0.5 models: prefix rows of the backbone's KV cache (1..1024 - horizon)
  allow_no_spatial_mlp: false  # true: also run a model without the spatial MLP (it ignores d: a baseline to compare
                               # against, as `pointact-rig eval` does); grounding and sub-goals still gate motion
  noise_seed: 1                # the flow's start noise is deterministic per seed and chunk seq

calibration: calibration.yaml  # camera calibration file (README "Calibration file"); required

dds:
  domain: 0                    # DDS domain id (ROS_DOMAIN_ID), 0..232
  profile: loopback            # loopback | robot | secure (a robot network: needs security) | default (Cyclone's, or CYCLONEDDS_URI) | path to an XML file
  # security:                  # DDS Security (README "DDS Security"; needed by profile secure)
  #   dir: /etc/pointact/security   # the files of pointact-security init (relative: to this file)
  #   role: pointactd              # this participant's identity and permissions
  chunk_deadline_ms: 250       # DDS deadline offered on action_chunk (>= one control period); a reader (pointact-arm)
                               # requesting a shorter one does not match. With on_blocked: no_chunk a blocked
                               # pointactd misses it by design, and the arm's watchdog stops the arm
  liveliness_lease_ms: 250     # automatic liveliness lease offered on action_chunk: a killed pointactd is seen as
                               # gone within it (pointact-arm requests its watchdog_ms)

control:
  mode: fixed_rate             # fixed_rate: tick every 1/rate_hz | back_to_back: tick as soon as the last chunk is out (2 ms apart at least, so DDS threads run under SCHED_FIFO)
                               # | lockstep: SIMULATION ONLY: one tick per rt/pointact/sim_tick sample, at its simulated
                               # time (the inputs it names, grounding included, are waited for, 1 s at most); every tick publishes (blocked:
                               # a hold); only with dds.profile loopback and no dds.security
  rate_hz: 10                  # tick rate (fixed_rate), and the retry rate while blocked (back_to_back)
  on_blocked: no_chunk         # no_chunk: publish nothing when an input is missing/stale/bad (one hold when motion
                               # stops; the arm's watchdog then holds) | hold: a KIND_HOLD heartbeat every tick
  dt_s: 0.1                    # duration of one chunk step, published in every chunk for the arm
  action_dim: 7                # values per step: dx dy dz rx ry rz gripper (more only if the model has them)
  log_ticks: false             # one log line per chunk (head and tick time, d)

limits:
  state_max_age_ms: 100        # robot state older than this: no motion (state_stale)
  features_max_age_ms: 1000    # VL features older than this: no motion (features_stale)
  depth_max_age_ms: 500        # newest depth frame older than this: health degraded (depth_stale)
  grounding_frame_tolerance_ms: 20  # a grounding is lifted with the depth frame nearest its image stamp, if this close
  keep_grounding_on_reject: false   # false: a rejected grounding clears the held targets (no motion until a good one)
  grounding_max_age_ms: 60000  # a held grounding whose image is older than this blocks motion (grounding_stale)
  grounding_before_episode_ms: 1000  # a grounding of an image taken more than this before the episode began (pointactd
                               # saw its instruction) is refused: a reused episode id never brings back an old target

safety:                        # the envelope every motion chunk must satisfy before it is published; a violation
                               # publishes no motion (a hold) with its own health reason, nothing is clipped
  workspace_min_m: [0.10, -0.60, 0.00]   # base frame box for every absolute step target T_ref · T_rel_k
  workspace_max_m: [0.90, 0.60, 0.90]    # (outside_workspace)
  max_step_translation_m: 0.05 # between consecutive steps, step 0 from the reference pose (step_limit)
  max_step_rotation_rad: 0.35  # (step_limit)
  max_speed_mps: 0.5           # step translation / dt_s (step_limit)
  max_rot_speed_radps: 3.5     # step rotation / dt_s (step_limit)
  gripper_min_m: 0.0           # gripper width command range (gripper_range)
  gripper_max_m: 0.08
  chunk_validity_ms: 0         # a motion chunk may run until observation + this (valid_until_ns); 0 or omitted: its
                               # whole horizon (horizon x dt_s). Every published number is also checked finite
                               # (output_invalid)

subgoal:                       # method.md §2: switch to placement when the gripper holds something and has risen
  closed_width_m: 0.04         # finger widths summed below this = closed
  empty_width_m: 0.002         # at or below this = shut on nothing (no switch)
  rise_m: 0.01                 # TCP rise after closing that switches to transport_to_placement

depth:                         # robust depth at a grounded pixel (runtime/geometry/robust_depth.h)
  window_px: 7                 # odd window side
  min_valid_fraction: 0.5      # of the window's pixels that must hold depth
  mad_k: 3.0                   # MAD outlier rejection factor (<= 0 disables)
  min_depth_m: 0.1
  max_depth_m: 10.0
  clip_window_at_border: false # false: a window crossing the image border rejects the grounding
  history_frames: 30           # stamped depth frames kept (30 = 1 s at 30 fps)

sensor:                        # omit the section for no camera (every grounding is then rejected)
  source: replay               # replay | dds_camera | none
  replay:                      # a recorded folder (README "Replay folder")
    folder: replay
    loop: true
    rate_scale: 1.0            # 2 = twice the recorded rate
  dds_camera:                  # realsense-ros topics (aligned depth 16UC1 in depth_scale units, rgb8/bgr8 color)
    depth_topic: rt/camera/camera/aligned_depth_to_color/image_raw
    color_topic: rt/camera/camera/color/image_raw
    info_topic: rt/camera/camera/color/camera_info
    camera_info_mismatch: block  # block: no depth (no motion) while camera_info disagrees with the calibration; warn

vlm_image:
  rate_hz: 2                   # JPEG color frames on rt/pointact/vlm_image; 0 = off
  jpeg_quality: 85

health:
  rate_hz: 5                   # rt/pointact/health

realtime:                      # each degrades to a warning when not permitted
  sched_fifo_priority: 0       # 1..99 = SCHED_FIFO for the control thread; 0 = normal scheduling
  lock_memory: false           # mlockall(MCL_CURRENT | MCL_FUTURE)
  cpus: ""                     # control thread affinity, e.g. "2,3"; empty = any
