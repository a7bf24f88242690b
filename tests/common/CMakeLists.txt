kinefit_test(common_test SOURCES text_test.cc files_test.cc output_set_test.cc DEPS kinefit_common nlohmann_json::nlohmann_json)
