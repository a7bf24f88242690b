kinefit_module(kinematics SOURCES kinematics.cc observability.cc clinical_angles.cc DEPS kinefit_model kinefit_math)
