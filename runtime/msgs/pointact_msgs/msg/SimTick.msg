# Simulator -> pointactd (control.mode: lockstep only): tick once now. stamp_ns is the simulated time
# the tick runs at; the *_stamp_ns name the inputs published for it (0: none), which pointactd waits for.
int64 stamp_ns
uint64 seq
int64 state_stamp_ns
int64 features_stamp_ns
int64 depth_stamp_ns
int64 grounding_source_stamp_ns
