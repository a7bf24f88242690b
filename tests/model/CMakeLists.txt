kinefit_test(model_test SOURCES model_file_test.cc DEPS kinefit_model)
