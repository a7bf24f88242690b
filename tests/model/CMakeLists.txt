kinefit_test(model_test SOURCES model_file_test.cc function_test.cc DEPS kinefit_model)
