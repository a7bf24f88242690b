# The `kinefit` Python package: the pybind11 extension kinefit._kinefit plus the pure
# Python files of python/kinefit, assembled in ${CMAKE_CURRENT_BINARY_DIR}/kinefit so that
# PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR} imports it (the tests, bench/python_bench.py).
pybind11_add_module(_kinefit MODULE src/module.cc src/convert.cc src/tracker.cc)
target_link_libraries(_kinefit PRIVATE kinefit_opensim kinefit_calibration kinefit_results kinefit_ik kinefit_motion kinefit_io
                                       kinefit_kinematics kinefit_model fmt::fmt)
target_compile_options(_kinefit PRIVATE -Wall -Wextra)
set(package_dir ${CMAKE_CURRENT_BINARY_DIR}/kinefit)
set_target_properties(_kinefit PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${package_dir})

set(package_files __init__.py __init__.pyi py.typed)
set(copied)
foreach(f ${package_files})
  add_custom_command(OUTPUT ${package_dir}/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/kinefit/${f} ${package_dir}/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/kinefit/${f} VERBATIM)
  list(APPEND copied ${package_dir}/${f})
endforeach()
add_custom_target(kinefit_python_package ALL DEPENDS ${copied})
add_dependencies(_kinefit kinefit_python_package)

if(KINEFIT_BUILD_TESTS)
  # pytest with Debian's interpreter; the CLI for the Python-vs-CLI comparisons.
  add_test(NAME python_tests
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_tests PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};KINEFIT_CLI=$<TARGET_FILE:kinefit>;KINEFIT_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    TIMEOUT 900)
endif()
