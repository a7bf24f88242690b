kinefit_test(cli_test SOURCES cli_test.cc DEPS kinefit_common)
add_dependencies(cli_test kinefit)
