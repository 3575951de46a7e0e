# One point of a VLM grounding. role: ROLE_TARGET (object to pick) or ROLE_PLACEMENT (where to put it).
uint8 ROLE_TARGET=0
uint8 ROLE_PLACEMENT=1
uint32 LABEL_CAPACITY=64

float64 u
float64 v
uint8 role
uint8[64] label
float32 confidence
