pointact_test(sensors_test SOURCES sensors_test.cpp DEPS pointact::sensors)
