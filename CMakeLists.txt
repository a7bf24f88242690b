cmake_minimum_required(VERSION 3.25)
project(kinefit VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(KINEFIT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(KINEFIT_BUILD_TESTS "Build the tests" ON)
option(KINEFIT_BUILD_BENCH "Build the benchmarks" ON)
option(KINEFIT_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; see fuzz/run-bounded)" OFF)

if(KINEFIT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# The Python module (python/, docs/python.md): on by default when pybind11 and the headers
# of Debian's Python are present, for Debian's interpreter (/usr/bin/python3: its pybind11
# and numpy are packaged for it; another python3 may come first on PATH). Never in the
# sanitizer build: the ASan runtime would have to be preloaded into python itself.
set(kinefit_python_default OFF)
if(NOT KINEFIT_SANITIZE)
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python interpreter the kinefit module is built for")
  endif()
  find_package(Python 3.8 QUIET COMPONENTS Interpreter Development.Module)
  if(Python_FOUND)
    set(PYBIND11_FINDPYTHON ON)
    find_package(pybind11 2.6 CONFIG QUIET)
    if(pybind11_FOUND)
      set(kinefit_python_default ON)
    endif()
  endif()
endif()
option(KINEFIT_PYTHON "Build the kinefit Python module (pybind11 + numpy)" ${kinefit_python_default})
if(KINEFIT_PYTHON)
  if(KINEFIT_SANITIZE)
    message(FATAL_ERROR "KINEFIT_PYTHON cannot be combined with KINEFIT_SANITIZE (python would need the ASan runtime preloaded)")
  endif()
  if(NOT pybind11_FOUND)
    message(FATAL_ERROR "KINEFIT_PYTHON needs pybind11 (Debian: pybind11-dev) and the Python headers (python3-dev)")
  endif()
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

# Shared data (models, sensor sets) are compiled in as their file text, so the built-in
# model is loaded by the same parser as a user's file and the binary runs from anywhere.
set(KINEFIT_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)

# Compiler flags (docs/benchmarks.md, bench/RESULTS.md "Compiler flags"): the build type's
# flags everywhere (-O2 in the release preset) and, for the modules of the per-frame solve
# where the time goes, KINEFIT_HOT_FLAGS on top: -O3, portable, 1.1–1.2× faster there.
# Not in Debug builds. No -march here: Eigen's fixed-size types change alignment with the
# instruction set, so modules built for different ones crash when linked together (seen:
# "double free or corruption"); the release-native preset builds everything -march=native.
set(KINEFIT_HOT_MODULES math kinematics ik)
set(KINEFIT_HOT_FLAGS "-O3" CACHE STRING "Extra compile flags of the per-frame modules (math, kinematics, ik) in optimised builds")
if(KINEFIT_HOT_FLAGS MATCHES "-march|-mavx|-msse")
  message(FATAL_ERROR "KINEFIT_HOT_FLAGS='${KINEFIT_HOT_FLAGS}': no instruction-set flags for some modules only (Eigen's "
                      "types would differ between modules); use the release-native preset to build everything for this CPU")
endif()

# kinefit_module(NAME SOURCES... DEPS ...): one folder of src/kinefit = one static library.
function(kinefit_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS" ${ARGN})
  add_library(kinefit_${name} STATIC ${M_SOURCES})
  target_include_directories(kinefit_${name} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(kinefit_${name} PUBLIC ${M_DEPS})
  target_compile_options(kinefit_${name} PRIVATE -Wall -Wextra -Wpedantic)
  if(name IN_LIST KINEFIT_HOT_MODULES AND NOT CMAKE_BUILD_TYPE STREQUAL "Debug")
    separate_arguments(hot_flags UNIX_COMMAND "${KINEFIT_HOT_FLAGS}")
    target_compile_options(kinefit_${name} PRIVATE ${hot_flags})
  endif()
  if(KINEFIT_PYTHON)  # the libraries go into the Python module (a shared object) too
    set_target_properties(kinefit_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  endif()
endfunction()

add_subdirectory(src/kinefit)
add_subdirectory(apps/kinefit)

if(KINEFIT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(KINEFIT_PYTHON)
  add_subdirectory(python)
endif()
if(KINEFIT_FUZZ)
  add_subdirectory(fuzz)
endif()
if(KINEFIT_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
