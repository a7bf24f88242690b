// Helpers for the io tests: scratch files and "throws InputError whose message contains".
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <initializer_list>
#include <string>
#include <string_view>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "test_util.h"

namespace kinefit::io::testing {

using kinefit::testing::ScratchDir;
using kinefit::testing::SharedData;
using kinefit::testing::ThrowsInputError;

inline std::filesystem::path WriteScratch(std::string_view file_name, std::string_view content) {
  const auto path = ScratchDir() / std::string(file_name);
  WriteFileAtomic(path, content);
  return path;
}

}  // namespace kinefit::io::testing
