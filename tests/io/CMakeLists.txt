kinefit_test(io_test
  SOURCES sto_test.cc
  DEPS kinefit_io)
