file(GLOB calibration_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(calibration_sources)
  kinefit_module(calibration SOURCES ${calibration_sources} DEPS kinefit_kinematics kinefit_motion kinefit_model kinefit_math fmt::fmt nlohmann_json::nlohmann_json)
endif()
