kinefit_test(math_test SOURCES so3_test.cc rigid_fit_test.cc DEPS kinefit_math)
