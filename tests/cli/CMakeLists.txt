kinefit_test(cli_test SOURCES cli_test.cc DEPS kinefit_common kinefit_io nlohmann_json::nlohmann_json)
add_dependencies(cli_test kinefit)
