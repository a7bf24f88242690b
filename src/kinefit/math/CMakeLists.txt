kinefit_module(math SOURCES so3.cc rigid_fit.cc DEPS kinefit_common Eigen3::Eigen)
