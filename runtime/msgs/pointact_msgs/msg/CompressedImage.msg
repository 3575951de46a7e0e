# pointactd -> VLM: a color frame; a grounding refers back to it by stamp_ns.
uint8 FORMAT_JPEG=0
uint32 DATA_CAPACITY=524288

int64 stamp_ns
uint32 width
uint32 height
uint8 format
uint32 data_length
uint8[524288] data
