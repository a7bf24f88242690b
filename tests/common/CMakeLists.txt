kinefit_test(common_test SOURCES text_test.cc files_test.cc DEPS kinefit_common)
