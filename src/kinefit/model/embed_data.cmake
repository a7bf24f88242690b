# cmake -DDATA_DIR=... -DOUT=... -P embed_data.cmake: writes a .cc with every data file
# as a raw string literal.
file(GLOB_RECURSE files RELATIVE ${DATA_DIR} ${DATA_DIR}/*.yaml)
list(SORT files)
set(body "#include \"kinefit/model/builtin_data.h\"\n#include <cstring>\nnamespace kinefit {\nnamespace {\nstruct Entry { const char* key; const char* text; };\nconst Entry kEntries[] = {\n")
foreach(f ${files})
  file(READ ${DATA_DIR}/${f} content)
  string(APPEND body "  {\"${f}\", R\"kinefit_raw(${content})kinefit_raw\"},\n")
endforeach()
string(APPEND body "};\n}  // namespace\nconst char* FindBuiltinData(const std::string& key) {\n  for (const Entry& e : kEntries) if (key == e.key) return e.text;\n  return nullptr;\n}\nstd::vector<std::string> BuiltinDataKeys() {\n  std::vector<std::string> out;\n  for (const Entry& e : kEntries) out.push_back(e.key);\n  return out;\n}\n}  // namespace kinefit\n")
file(WRITE ${OUT}.new "${body}")
execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different ${OUT}.new ${OUT})
