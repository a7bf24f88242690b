# Each solver is its own file family (lm_solver, penalty_solver, ...) plus the tracker.
file(GLOB ik_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
kinefit_module(ik SOURCES ${ik_sources} DEPS kinefit_kinematics kinefit_motion kinefit_model fmt::fmt)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/penalty_solver.cc)
  target_compile_definitions(kinefit_ik PUBLIC KINEFIT_HAS_PENALTY=1)
endif()
