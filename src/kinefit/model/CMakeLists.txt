file(GLOB_RECURSE KINEFIT_DATA_FILES CONFIGURE_DEPENDS ${KINEFIT_DATA_DIR}/*.yaml)
set(builtin_cc ${CMAKE_CURRENT_BINARY_DIR}/builtin_data.cc)
add_custom_command(
  OUTPUT ${builtin_cc}
  COMMAND ${CMAKE_COMMAND} -DDATA_DIR=${KINEFIT_DATA_DIR} -DOUT=${builtin_cc} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_data.cmake
  DEPENDS ${KINEFIT_DATA_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_data.cmake
  COMMENT "Embedding built-in models and sensor sets")
kinefit_module(model SOURCES function.cc model.cc model_spec.cc model_file.cc ${builtin_cc}
               DEPS kinefit_math kinefit_common yaml-cpp fmt::fmt)
