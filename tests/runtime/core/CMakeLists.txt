pointact_test(core_test SOURCES core_test.cpp status_cli_test.cpp durable_file_test.cpp DEPS pointact::core)
