kinefit_module(common SOURCES error.cc files.cc text.cc)
