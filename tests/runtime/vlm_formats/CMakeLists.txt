pointact_test(vlm_formats_test SOURCES vlm_reply_test.cpp DEPS pointact::vlm_formats)
