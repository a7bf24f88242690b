kinefit_test(opensim_test
  SOURCES osim_model_test.cc osim_shared_test.cc osim_kinematics_test.cc imu_frames_test.cc ik_setup_test.cc ik_outputs_test.cc osim_core_test.cc ik_tool_test.cc coordinate_file_test.cc imu_tool_test.cc
  DEPS kinefit_opensim kinefit_opensim_ik kinefit_ik
  PREFIX opensim.)
