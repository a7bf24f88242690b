kinefit_test(motion_test SOURCES measurements_test.cc DEPS kinefit_motion)
