kinefit_module(math SOURCES so3.cc rigid_fit.cc resample.cc DEPS kinefit_common Eigen3::Eigen fmt::fmt)
