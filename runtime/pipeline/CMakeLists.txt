# The control tick (DESIGN.md §1): input checks, sub-goal switching, lift, displacement, head inference,
# unnormalisation into the relative-EE action layout. No DDS here: the node feeds it plain samples,
# so tests and benchmarks drive it directly.
pointact_library(pipeline
  SOURCES
    src/tick_types.cpp
    src/subgoal.cpp
    src/grounding.cpp
    src/state_check.cpp
    src/flow_noise.cpp
    src/vl_features.cpp
    src/prefix_kv.cpp
    src/pipeline.cpp
  DEPS pointact::geometry pointact::safety pointact::vlm_formats pointact::sensors pointact::models pointact::core)

