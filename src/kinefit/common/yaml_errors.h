// yaml-cpp's type errors as kinefit's input errors. A file that holds a list where a name
// belongs (`name: [1, 2]`) or a mapping where a number belongs makes yaml-cpp throw
// BadConversion or InvalidNode deep inside a parser; without this they reach the user as
// "internal error: bad conversion" with neither the file nor what was expected.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>

#include "kinefit/common/error.h"

namespace kinefit {

inline InputError YamlTypeError(const std::string& file, const YAML::Exception& e) {
  const std::string what =
      "a value of the wrong type here (e.g. a list or a mapping where a single name or number belongs, or a key "
      "looked up in a list): check this entry against the format's documentation (yaml-cpp: " + e.msg + ")";
  if (e.mark.is_null()) return InputError::InFile(file, what);
  return InputError::AtLine(file, e.mark.line + 1, what);
}

// Runs `parse` (a parser of the YAML file `file`) with yaml-cpp's errors turned into
// InputError "FILE:LINE: ..." (the line where yaml-cpp knows it).
template <class F>
auto WithYamlErrors(const std::string& file, F&& parse) -> decltype(parse()) {
  try {
    return parse();
  } catch (const YAML::Exception& e) {
    throw YamlTypeError(file, e);
  }
}

}  // namespace kinefit
