# pointactd -> arm: one action chunk. actions is horizon x action_dim, row-major; per step
# [dx dy dz rx ry rz gripper]: an EE transform relative to the reference pose (the observation's TCP
# pose), rotation as a rotation vector composed in SO(3), then an absolute gripper width (m).
# KIND_HOLD (0, so a zeroed chunk never moves): an explicit "stay where you are" (horizon 0).
# Step k (0-based) is the pose to reach at observation_stamp_ns + (k + 1) * dt_s; nothing of the chunk
# may be executed after valid_until_ns (<= observation_stamp_ns + horizon * dt_s). reference_valid 0:
# the reference pose is unknown (a hold sent while the robot state was missing, stale or invalid).
uint8 KIND_HOLD=0
uint8 KIND_MOTION=1
uint8 SUBGOAL_REACH_TARGET=0
uint8 SUBGOAL_TRANSPORT_TO_PLACEMENT=1
uint32 ACTIONS_CAPACITY=1024

uint64 seq
int64 observation_stamp_ns
int64 publish_stamp_ns
int64 valid_until_ns
uint64 episode_id
uint8 kind
uint8 reference_valid
float64[3] reference_position_m
float64[3] reference_rotvec_rad
uint16 horizon
uint16 action_dim
float32 dt_s
float32[1024] actions
uint8 subgoal
float64[3] target_point_m
float64[3] displacement_m
uint32 inference_latency_us
