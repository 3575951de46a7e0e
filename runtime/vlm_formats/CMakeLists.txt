# The VLM point formats (Qwen3-VL, Molmo, Gemini Robotics-ER), their default prompts, and the one
# strict, allocation-free reply parser: pointactd and the VLM bridge (vlm/) both use it. No DDS.
pointact_library(vlm_formats
  SOURCES
    src/reply_format.cpp
    src/vlm_reply.cpp
  DEPS pointact::core)
