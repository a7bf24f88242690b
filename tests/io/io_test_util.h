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

namespace kinefit::io::testing {

// A per-test scratch directory under the system temp dir, emptied on creation.
inline std::filesystem::path ScratchDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  auto dir = std::filesystem::temp_directory_path() / "kinefit_io_test" /
             (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::filesystem::path WriteScratch(std::string_view file_name, std::string_view content) {
  const auto path = ScratchDir() / std::string(file_name);
  WriteFileAtomic(path, content);
  return path;
}

// Path of a file in ../shared/data, or empty when the folder is absent.
inline std::filesystem::path SharedData(const std::string& relative) {
  return std::filesystem::path(KINEFIT_SHARED_DIR) / "data" / relative;
}

#define KINEFIT_REQUIRE_SHARED(path)                                             \
  do {                                                                           \
    if (!std::filesystem::exists(path)) {                                        \
      GTEST_SKIP() << "../shared/data not found: " << (path).string();           \
    }                                                                            \
  } while (0)

// Runs `fn`, expects an InputError whose message contains every fragment.
inline ::testing::AssertionResult ThrowsInputError(const std::function<void()>& fn,
                                                   std::initializer_list<std::string_view> fragments) {
  try {
    fn();
  } catch (const InputError& e) {
    const std::string what = e.what();
    for (std::string_view f : fragments) {
      if (what.find(f) == std::string::npos) {
        return ::testing::AssertionFailure() << "message \"" << what << "\" lacks \"" << f << "\"";
      }
    }
    return ::testing::AssertionSuccess() << what;
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure() << "threw a non-InputError: " << e.what();
  }
  return ::testing::AssertionFailure() << "did not throw";
}

}  // namespace kinefit::io::testing
