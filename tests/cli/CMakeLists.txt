kinefit_test(cli_test SOURCES cli_test.cc options_test.cc interrupt_test.cc DEPS kinefit_common kinefit_io nlohmann_json::nlohmann_json)
target_compile_definitions(cli_test PRIVATE KINEFIT_VERSION_FOR_TESTS="${PROJECT_VERSION}")
add_dependencies(cli_test kinefit)
