# Google Benchmark programs. Run them pinned to one CPU: see bench/RESULTS.md.
# The default solver (issue 3): µs per frame, iterations, heap allocations per frame.
add_executable(ik_benchmark ik_benchmark.cc)
target_link_libraries(ik_benchmark PRIVATE kinefit_ik kinefit_synth kinefit_opensim kinefit_opensim_ik benchmark::benchmark)
target_include_directories(ik_benchmark PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # general_model.h: the chain model
# The gait2354 scenarios read ../shared when it is there (bench_scenarios.h); the
# agreement test gets the same path from kinefit_test, which reads this variable.
get_filename_component(KINEFIT_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared ABSOLUTE)
target_compile_definitions(ik_benchmark PRIVATE KINEFIT_SHARED_DIR="${KINEFIT_SHARED_DIR}")
# The thesis's penalty solver (issue 4): faithful vs robust mode, µs per frame.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/penalty_benchmark.cc AND EXISTS ${PROJECT_SOURCE_DIR}/src/kinefit/ik/penalty_solver.cc)
  add_executable(penalty_benchmark penalty_benchmark.cc)
  target_link_libraries(penalty_benchmark PRIVATE kinefit_ik kinefit_synth benchmark::benchmark)
endif()

# Issue 8: Simbody's Assembler (OpenSim's IK engine) on the same model and data, for
# µs-per-frame ratios (simbody_benchmark) and a check that it finds the same postures
# (simbody_agreement_test). ON when Debian's libsimbody-dev (SimbodyConfig.cmake) is
# found; only these bench targets link Simbody, never the kinefit libraries.
find_package(Simbody CONFIG QUIET)
include(CMakeDependentOption)
cmake_dependent_option(KINEFIT_SIMBODY_BASELINE "Build the Simbody Assembler baseline (bench/simbody_*)" ON
                       "Simbody_FOUND" OFF)
if(KINEFIT_SIMBODY_BASELINE)
  # One translation unit includes Simbody.h; the benchmark and the test share it.
  add_library(kinefit_simbody_baseline STATIC simbody_baseline.cc)
  target_include_directories(kinefit_simbody_baseline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(kinefit_simbody_baseline PUBLIC kinefit_kinematics kinefit_motion
                        PRIVATE SimTKsimbody SimTKmath SimTKcommon)
  # -Wno-array-bounds: GCC 12 flags Simbody's own strided Mat33 column views (Vec.h),
  # inlined from its headers; nothing in this file indexes out of bounds.
  target_compile_options(kinefit_simbody_baseline PRIVATE -Wall -Wextra -Wno-array-bounds)
  # Simbody 3.7's headers are C++17 (C++20's reversed operator== makes its index
  # comparisons ambiguous); simbody_baseline.h is written to be valid in both.
  set_target_properties(kinefit_simbody_baseline PROPERTIES CXX_STANDARD 17)

  add_executable(simbody_benchmark simbody_benchmark.cc)
  target_link_libraries(simbody_benchmark PRIVATE kinefit_simbody_baseline kinefit_ik kinefit_synth kinefit_opensim
                        benchmark::benchmark)
  target_compile_definitions(simbody_benchmark PRIVATE KINEFIT_SHARED_DIR="${KINEFIT_SHARED_DIR}")

  if(COMMAND kinefit_test)  # defined by tests/ when KINEFIT_BUILD_TESTS is ON
    find_package(GTest REQUIRED)  # its imported targets are local to tests/: import them here too
    include(GoogleTest)
    kinefit_test(simbody_agreement_test SOURCES simbody_agreement_test.cc
                 DEPS kinefit_simbody_baseline kinefit_ik kinefit_synth kinefit_opensim)
  endif()
endif()

# Issue 19: OpenSense's IMU IK on the Rajagopal model and the tutorial's walk (../shared).
add_executable(imu_benchmark imu_benchmark.cc)
target_link_libraries(imu_benchmark PRIVATE kinefit_opensim_ik benchmark::benchmark)
target_compile_definitions(imu_benchmark PRIVATE KINEFIT_SHARED_DIR="${KINEFIT_SHARED_DIR}")
# Issues 16 and 18: whole trials in parallel threads on one shared model (speed-up 1 → 2 threads).
add_executable(thread_benchmark thread_benchmark.cc)
target_link_libraries(thread_benchmark PRIVATE kinefit_ik kinefit_synth kinefit_opensim benchmark::benchmark)
target_compile_definitions(thread_benchmark PRIVATE KINEFIT_SHARED_DIR="${KINEFIT_SHARED_DIR}")
