# OpenSim files: .osim models into a ModelSpec, tool setups, and IK outputs as OpenSim
# writes them. Needs model (the spec and functions), io (sto tables) and pugixml.
find_package(pugixml REQUIRED)
kinefit_module(opensim
  SOURCES xml.cc functions.cc osim_model.cc imu_frames.cc ik_setup.cc ik_outputs.cc
  DEPS kinefit_model kinefit_math kinefit_common kinefit_io pugixml::pugixml fmt::fmt)
# OpenSim's IK tool and OpenSense's IMU tools on kinefit's solver (ik_tool.h, imu_tool.h): the reader plus the ik module.
kinefit_module(opensim_ik SOURCES ik_tool.cc coordinate_file.cc imu_tool.cc DEPS kinefit_opensim kinefit_ik)
