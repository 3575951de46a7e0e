pointact_test(models_test SOURCES safetensors_test.cpp DEPS pointact::models)
