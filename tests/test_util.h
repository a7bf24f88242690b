// Helpers shared by the test binaries: per-test scratch directories, the public
// recordings in ../shared/data (tests skip where it is absent), and "throws an
// InputError whose message contains ...".
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <initializer_list>
#include <string>
#include <string_view>

#include "kinefit/common/error.h"

namespace kinefit::testing {

// A per-test scratch directory under the system temp dir, emptied on creation.
inline std::filesystem::path ScratchDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  auto dir = std::filesystem::temp_directory_path() / "kinefit_test" /
             (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// Path of a file in ../shared/data (it may not exist: see KINEFIT_REQUIRE_SHARED).
inline std::filesystem::path SharedData(const std::string& relative) {
  return std::filesystem::path(KINEFIT_SHARED_DIR) / "data" / relative;
}

#define KINEFIT_REQUIRE_SHARED(path)                                                      \
  do {                                                                                    \
    if (!std::filesystem::exists(path)) {                                                 \
      GTEST_SKIP() << "../shared/data not found (real recordings): " << (path).string(); \
    }                                                                                     \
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

}  // namespace kinefit::testing
