# Each solver is its own file family (lm_solver, penalty_solver, ...) plus the tracker.
file(GLOB ik_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
kinefit_module(ik SOURCES ${ik_sources} DEPS kinefit_kinematics kinefit_motion kinefit_model fmt::fmt)
