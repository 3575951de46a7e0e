# pi0.5's backbone -> pointactd: one layer of the prefix KV cache of one observation; an observation is
# num_layers samples with one observation_id. data holds K then V, each [num_tokens][kv_width] of dtype,
# row-major, after RoPE (as the backbone's cache holds them). valid[t] = 1: token t is attended.
uint8 DTYPE_BF16=1
uint8 DTYPE_F16=2
uint32 MAX_LAYERS=64
uint32 MAX_TOKENS=1024
uint32 DATA_CAPACITY=1048576

int64 stamp_ns
uint64 episode_id
uint64 observation_id
uint32 layer
uint32 num_layers
uint32 num_tokens
uint32 kv_width
uint8 dtype
uint8[1024] valid
uint32 data_length
uint8[1048576] data
