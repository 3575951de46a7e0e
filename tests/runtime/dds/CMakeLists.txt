pointact_test(dds_test SOURCES dds_test.cpp DEPS pointact::dds)
