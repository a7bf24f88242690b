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

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

# Shared data (models, sensor sets) are compiled in as their file text, so the built-in
# model is loaded by the same parser as a user's file and the binary runs from anywhere.
set(KINEFIT_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)

# kinefit_module(NAME SOURCES... DEPS ...): one folder of src/kinefit = one static library.
function(kinefit_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS" ${ARGN})
  add_library(kinefit_${name} STATIC ${M_SOURCES})
  target_include_directories(kinefit_${name} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(kinefit_${name} PUBLIC ${M_DEPS})
  target_compile_options(kinefit_${name} PRIVATE -Wall -Wextra -Wpedantic)
endfunction()

add_subdirectory(src/kinefit)
add_subdirectory(apps/kinefit)

if(KINEFIT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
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
