# Google Benchmark programs. Run them pinned to one CPU: see bench/RESULTS.md.
foreach(b IN ITEMS ${KINEFIT_BENCHES})
endforeach()
