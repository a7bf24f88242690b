kinefit_module(kinematics SOURCES kinematics.cc observability.cc DEPS kinefit_model kinefit_math)
