kinefit_test(batch_test SOURCES batch_test.cc DEPS kinefit_batch kinefit_io kinefit_common nlohmann_json::nlohmann_json PREFIX batch.)
add_dependencies(batch_test kinefit)
