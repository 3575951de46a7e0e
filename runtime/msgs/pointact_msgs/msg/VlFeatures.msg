# Backbone -> pointactd: VL token features, num_tokens x width elements of dtype, row-major in data.
uint8 DTYPE_F32=0
uint8 DTYPE_BF16=1
uint8 DTYPE_F16=2
uint32 MAX_TOKENS=256
uint32 DATA_CAPACITY=1048576

int64 stamp_ns
uint64 episode_id
uint32 num_tokens
uint32 width
uint8 dtype
uint8[256] image_mask
uint8[256] attention_mask
uint32 data_length
uint8[1048576] data
