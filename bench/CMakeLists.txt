# Google Benchmark programs. Run them pinned to one CPU: see bench/RESULTS.md.
# The default solver (issue 3): µs per frame, iterations, heap allocations per frame.
add_executable(ik_benchmark ik_benchmark.cc)
target_link_libraries(ik_benchmark PRIVATE kinefit_ik kinefit_synth benchmark::benchmark)
# The thesis's penalty solver (issue 4): faithful vs robust mode, µs per frame.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/penalty_benchmark.cc AND EXISTS ${PROJECT_SOURCE_DIR}/src/kinefit/ik/penalty_solver.cc)
  add_executable(penalty_benchmark penalty_benchmark.cc)
  target_link_libraries(penalty_benchmark PRIVATE kinefit_ik kinefit_synth benchmark::benchmark)
endif()
