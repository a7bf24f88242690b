find_package(GTest REQUIRED)
include(GoogleTest)

# Tests that read ../shared/data find it here; they skip with a message when it is absent.
get_filename_component(KINEFIT_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared ABSOLUTE)

# kinefit_test(NAME SOURCES... DEPS ... [PREFIX P]): one gtest binary, registered test by
# test (names prefixed with P, e.g. "opensim.", so that ctest -R selects the module).
function(kinefit_test name)
  cmake_parse_arguments(T "" "PREFIX" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_DEPS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    KINEFIT_SHARED_DIR="${KINEFIT_SHARED_DIR}"
    KINEFIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    KINEFIT_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} TEST_PREFIX "${T_PREFIX}" DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

foreach(module common math model kinematics motion io opensim synth calibration ik report cli faults batch)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
add_subdirectory(realdata)
