pointact_test(safety_test SOURCES envelope_test.cpp DEPS pointact::safety)
