# OpenSim files: .osim models into a ModelSpec, tool setups, and IK outputs as OpenSim
# writes them. Needs model (the spec and functions), io (sto tables) and pugixml.
find_package(pugixml REQUIRED)
# function.cc is compiled here while kinefit_model does not build on this branch (the
# core rewrite of issue 11 is in progress): replace it by kinefit_model once it builds.
kinefit_module(opensim
  SOURCES xml.cc functions.cc osim_model.cc imu_frames.cc ik_setup.cc ik_outputs.cc
          ${PROJECT_SOURCE_DIR}/src/kinefit/model/function.cc
  DEPS kinefit_math kinefit_common kinefit_io pugixml::pugixml fmt::fmt)
