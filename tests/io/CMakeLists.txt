kinefit_test(io_test
  SOURCES sto_test.cc trc_test.cc opensense_test.cc c3d_test.cc c3d_quirks_test.cc force_plates_test.cc
  DEPS kinefit_io)
