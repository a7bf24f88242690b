# libFuzzer targets for the io readers (clang only): fuzz_c3d (ParseC3d), fuzz_trc
# (ParseTrc), fuzz_sto (ParseSto and ParseOpenSenseQuaternions). Each target also checks
# that whatever the reader accepts and the writer agrees to write reads back. fuzz_yaml:
# the YAML inputs (model, sensor set, sensor map, weights), which must be accepted or
# refused with InputError.
#
#  - In the project: -DKINEFIT_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ (the top-level
#    CMakeLists adds this folder when the option is on).
#  - Standalone, as fuzz/run-bounded does: cmake -S fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++
#
# The io and common sources are compiled again here with coverage instrumentation
# (-fsanitize=fuzzer-no-link), independent of the project's own libraries.
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  cmake_minimum_required(VERSION 3.25)
  project(kinefit_fuzz LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE RelWithDebInfo)
  endif()
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)
  find_package(fmt REQUIRED)
endif()

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "kinefit fuzz targets need clang++ for libFuzzer; this build uses ${CMAKE_CXX_COMPILER_ID}. "
                      "Configure with -DCMAKE_CXX_COMPILER=clang++.")
endif()

get_filename_component(KINEFIT_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)
file(GLOB KINEFIT_FUZZ_IO_SOURCES CONFIGURE_DEPENDS ${KINEFIT_ROOT}/src/kinefit/io/*.cc)
set(KINEFIT_FUZZ_SOURCES
  ${KINEFIT_ROOT}/src/kinefit/common/error.cc
  ${KINEFIT_ROOT}/src/kinefit/common/files.cc
  ${KINEFIT_ROOT}/src/kinefit/common/text.cc
  ${KINEFIT_FUZZ_IO_SOURCES})
set(KINEFIT_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                       -fno-omit-frame-pointer -g)

add_library(kinefit_fuzz_io STATIC ${KINEFIT_FUZZ_SOURCES})
target_include_directories(kinefit_fuzz_io PUBLIC ${KINEFIT_ROOT}/src)
target_link_libraries(kinefit_fuzz_io PUBLIC Eigen3::Eigen fmt::fmt)
target_compile_options(kinefit_fuzz_io PRIVATE ${KINEFIT_FUZZ_FLAGS})

# The YAML inputs need the model (with its built-in files), the sensor maps and the
# weights file on top of the io sources.
find_package(yaml-cpp REQUIRED)
set(KINEFIT_DATA_DIR ${KINEFIT_ROOT}/data)
file(GLOB_RECURSE KINEFIT_FUZZ_DATA_FILES CONFIGURE_DEPENDS ${KINEFIT_DATA_DIR}/*.yaml)
set(fuzz_builtin_cc ${CMAKE_CURRENT_BINARY_DIR}/fuzz_builtin_data.cc)
add_custom_command(
  OUTPUT ${fuzz_builtin_cc}
  COMMAND ${CMAKE_COMMAND} -DDATA_DIR=${KINEFIT_DATA_DIR} -DOUT=${fuzz_builtin_cc} -P ${KINEFIT_ROOT}/src/kinefit/model/embed_data.cmake
  DEPENDS ${KINEFIT_FUZZ_DATA_FILES} ${KINEFIT_ROOT}/src/kinefit/model/embed_data.cmake
  COMMENT "Embedding built-in models and sensor sets (fuzz)")
file(GLOB KINEFIT_FUZZ_YAML_SOURCES CONFIGURE_DEPENDS ${KINEFIT_ROOT}/src/kinefit/math/*.cc ${KINEFIT_ROOT}/src/kinefit/model/*.cc
     ${KINEFIT_ROOT}/src/kinefit/motion/*.cc)
add_library(kinefit_fuzz_yaml STATIC ${KINEFIT_FUZZ_YAML_SOURCES} ${KINEFIT_ROOT}/src/kinefit/results/weights_file.cc ${fuzz_builtin_cc})
target_link_libraries(kinefit_fuzz_yaml PUBLIC kinefit_fuzz_io yaml-cpp)
target_compile_options(kinefit_fuzz_yaml PRIVATE ${KINEFIT_FUZZ_FLAGS})

foreach(name c3d trc sto)
  add_executable(fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}_fuzzer.cc)
  target_compile_options(fuzz_${name} PRIVATE ${KINEFIT_FUZZ_FLAGS})
  target_link_libraries(fuzz_${name} PRIVATE kinefit_fuzz_io)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()

add_executable(fuzz_yaml ${CMAKE_CURRENT_SOURCE_DIR}/yaml_fuzzer.cc)
target_compile_options(fuzz_yaml PRIVATE ${KINEFIT_FUZZ_FLAGS})
target_link_libraries(fuzz_yaml PRIVATE kinefit_fuzz_yaml)
target_link_options(fuzz_yaml PRIVATE -fsanitize=fuzzer,address,undefined)
