# One binary per *_test.cc. cli_test also compiles the `kinefit calibrate` command
# (apps/kinefit/cmd_calibrate.cc) into a harness that behaves like main.cc.
file(GLOB calibration_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${calibration_tests})
  get_filename_component(name ${src} NAME_WE)
  if(name STREQUAL "cli_test")
    kinefit_test(calibration_${name} SOURCES ${src} ${PROJECT_SOURCE_DIR}/apps/kinefit/cmd_calibrate.cc
                 ${PROJECT_SOURCE_DIR}/apps/kinefit/option_checks.cc
                 DEPS kinefit_calibration kinefit_synth kinefit_motion kinefit_opensim CLI11::CLI11 fmt::fmt)
    # cmd_calibrate.cc records the version in its provenance, as the kinefit binary does.
    target_compile_definitions(calibration_cli_test PRIVATE KINEFIT_VERSION="${PROJECT_VERSION}")
  else()
    kinefit_test(calibration_${name} SOURCES ${src} DEPS kinefit_calibration kinefit_synth kinefit_results)
  endif()
endforeach()
