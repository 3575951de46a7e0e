# pointact-vlm -> all: how the bridge to the VLM server is doing. reasons is a bitmask of REASON_*.
uint8 STATE_OK=0
uint8 STATE_DEGRADED=1
uint8 STATE_FAULT=2
uint32 REASON_UNREACHABLE=1
uint32 REASON_HTTP_ERROR=2
uint32 REASON_SLOW=4
uint32 REASON_MALFORMED=8
uint32 REASON_GAVE_UP=16
uint32 REASON_NO_IMAGE=32
uint32 DETAIL_CAPACITY=160

int64 stamp_ns
uint8 state
uint32 reasons
uint64 episode_id
uint64 requests
uint64 failures
uint64 groundings
int32 last_http_status
uint32 last_latency_us
uint32 latency_p50_us
uint32 latency_p99_us
uint8[160] detail
