kinefit_module(motion SOURCES measurements.cc DEPS kinefit_math kinefit_common fmt::fmt)
