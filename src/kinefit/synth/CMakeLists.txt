kinefit_module(synth SOURCES motion.cc synth.cc DEPS kinefit_kinematics kinefit_motion kinefit_io kinefit_model fmt::fmt)
