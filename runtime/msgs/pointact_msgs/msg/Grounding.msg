# VLM -> pointactd: the grounded points of one VLM reply, referring to the image stamped source_stamp_ns.
# Either num_points > 0 (points filled), or num_points = 0 and reply holds the VLM's raw JSON answer
# (reply_length bytes), which pointactd parses itself.
uint8 COORD_PIXELS=0
uint8 COORD_NORMALIZED_1000=1
uint32 MAX_POINTS=2
uint32 REPLY_CAPACITY=4096

int64 source_stamp_ns
uint64 episode_id
uint32 image_width
uint32 image_height
uint8 coord_mode
uint8 num_points
GroundingPoint[2] points
uint32 reply_length
uint8[4096] reply
