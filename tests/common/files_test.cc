#include "kinefit/common/files.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "kinefit/common/error.h"

namespace kinefit {
namespace {

TEST(Files, AtomicWriteThenRead) {
  const auto dir = std::filesystem::temp_directory_path() / "kinefit_files_test" / "sub";
  std::filesystem::remove_all(dir.parent_path());
  const auto path = dir / "a.txt";
  WriteFileAtomic(path, "hello\n");
  EXPECT_EQ(ReadFile(path), "hello\n");
  WriteFileAtomic(path, "second");
  EXPECT_EQ(ReadFile(path), "second");
  // No temporary file is left behind.
  int n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++n;
  EXPECT_EQ(n, 1);
}

TEST(Files, ReadMissingFileNamesIt) {
  try {
    ReadFile("/nonexistent/kinefit.txt");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/kinefit.txt"), std::string::npos);
  }
}

TEST(Files, ReadRefusesOversizedFile) {
  const auto path = std::filesystem::temp_directory_path() / "kinefit_files_big.txt";
  WriteFileAtomic(path, std::string(100, 'x'));
  EXPECT_THROW(ReadFile(path, 10), InputError);
}

}  // namespace
}  // namespace kinefit
