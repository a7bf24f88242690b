# The run report: its data assembly (C++), and the page in a real browser.
kinefit_test(report_data_test SOURCES report_data_test.cc DEPS kinefit_report kinefit_synth kinefit_results kinefit_ik kinefit_kinematics kinefit_motion)

# The browser test drives Debian's Chromium with playwright-core from the report's own
# npm install (src/kinefit/report/CMakeLists.txt); it skips (exit 77) without Chromium.
# Serial: it times the page, and the other tests would share its two cores.
add_test(NAME report_browser
         COMMAND ${KINEFIT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/report_browser_test.mjs
                 --kinefit $<TARGET_FILE:kinefit>
                 --modules ${KINEFIT_WEB_MODULES}
                 --work ${CMAKE_CURRENT_BINARY_DIR}/browser-run
                 --shots ${PROJECT_SOURCE_DIR}/out/report)
set_tests_properties(report_browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 RUN_SERIAL TRUE)
