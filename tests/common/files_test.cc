#include "kinefit/common/files.h"

#include <gtest/gtest.h>

#include <sys/stat.h>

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

TEST(Files, FifoAndDirectoryAreRefusedWithoutBlocking) {
  const auto dir = std::filesystem::temp_directory_path() / "kinefit_files_test_fifo";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto fifo = dir / "pipe.trc";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  // Opening a FIFO without a writer would block: the check comes first.
  for (const auto& path : {fifo, dir}) {
    try {
      ReadFile(path);
      FAIL() << path;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    }
  }
}

TEST(Files, ReadFileHeadReadsOnlyThePrefix) {
  const auto path = std::filesystem::temp_directory_path() / "kinefit_files_test_head.txt";
  WriteFileAtomic(path, "0123456789");
  EXPECT_EQ(ReadFileHead(path, 4), "0123");
  EXPECT_EQ(ReadFileHead(path, 100), "0123456789");
}

}  // namespace
}  // namespace kinefit
