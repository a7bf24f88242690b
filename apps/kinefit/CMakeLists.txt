# The CLI: one source per command (cmd_*.cc), registered in main.cc.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(kinefit ${cli_sources})
target_link_libraries(kinefit PRIVATE kinefit_opensim_ik kinefit_synth kinefit_kinematics kinefit_model kinefit_io CLI11::CLI11 fmt::fmt)
foreach(optional calibration ik results report batch)
  if(TARGET kinefit_${optional})
    target_link_libraries(kinefit PRIVATE kinefit_${optional})
  endif()
endforeach()
target_compile_options(kinefit PRIVATE -Wall -Wextra)
target_compile_definitions(kinefit PRIVATE KINEFIT_VERSION="${PROJECT_VERSION}")
# CLI11 is header-only and heavy; every command includes it: parse it once.
target_precompile_headers(kinefit PRIVATE <CLI/CLI.hpp> <fmt/format.h>)
