kinefit_test(synth_test SOURCES synth_test.cc motion_test.cc DEPS kinefit_synth)
