# The whole pipeline on the public recordings in ../shared/data (calibration, then IK):
# functional calibration exercises, the gait2354 walk against OpenSim's IK, and the
# OpenSense IMU walk, in one binary. Every test skips with a message when ../shared is absent.
file(GLOB realdata_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
if(realdata_sources)
  kinefit_test(realdata_test SOURCES ${realdata_sources}
               DEPS kinefit_calibration kinefit_opensim kinefit_results kinefit_motion kinefit_io kinefit_kinematics kinefit_model)
endif()
