# Arm -> pointactd: TCP pose in the robot base frame, finger widths, joints.
uint32 MAX_JOINTS=7
uint32 FLAG_ESTOP=1
uint32 FLAG_FAULT=2

int64 stamp_ns
float64[3] tcp_position_m
float64[3] tcp_rotvec_rad
float64[2] finger_width_m
uint8 num_joints
float64[7] joint_position_rad
uint32 flags
