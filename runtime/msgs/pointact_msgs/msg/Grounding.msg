# VLM -> pointactd: the grounded points of one VLM reply, referring to the image stamped source_stamp_ns.
# Points (num_points 2), the VLM's raw answer (reply_length bytes of reply, in reply_format), or both (the
# bridge pointact-vlm sends both): pointactd parses a reply itself, and points must agree with it.
# model and request_latency_us say which model answered and how long the request took.
uint8 COORD_PIXELS=0
uint8 COORD_NORMALIZED_1000=1
uint32 MAX_POINTS=2
uint32 REPLY_CAPACITY=4096
uint8 FORMAT_QWEN3VL=0
uint8 FORMAT_MOLMO=1
uint8 FORMAT_GEMINI_ER=2
uint32 MODEL_CAPACITY=64

int64 source_stamp_ns
uint64 episode_id
uint32 image_width
uint32 image_height
uint8 coord_mode
uint8 num_points
GroundingPoint[2] points
uint32 reply_length
uint8[4096] reply
uint8 reply_format
uint32 model_length
uint8[64] model
uint32 request_latency_us
