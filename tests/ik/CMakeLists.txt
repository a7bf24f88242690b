# One test binary per *_test.cc, so one solver's tests never block another's build.
file(GLOB ik_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${ik_tests})
  get_filename_component(name ${src} NAME_WE)
  kinefit_test(ik_${name} SOURCES ${src} DEPS kinefit_ik kinefit_results kinefit_synth)
endforeach()
