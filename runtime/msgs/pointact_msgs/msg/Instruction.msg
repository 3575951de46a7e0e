# Operator -> all: the task of an episode; a new episode_id resets the sub-goal.
uint32 TEXT_CAPACITY=512

int64 stamp_ns
uint64 episode_id
uint32 text_length
uint8[512] text
