// The files under data/ (built-in models, sensor sets), compiled into the library so
// that the same parser reads them as a user's files and the binary runs from anywhere.
#pragma once

#include <string>
#include <vector>

namespace kinefit {

// Text of "models/lower-limb.yaml" etc., or nullptr.
const char* FindBuiltinData(const std::string& key);
std::vector<std::string> BuiltinDataKeys();

}  // namespace kinefit
