// The output set's commit reads the staged files back a block at a time (long trials'
// outputs are large): the finite-number check still sees a token split by a block's end,
// and the manifest's size and hash are those of the whole file. AtomicFileWriter writes
// in pieces and leaves nothing behind without Commit().
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "kinefit/common/error.h"
#include "kinefit/common/file_id.h"
#include "kinefit/common/files.h"
#include "kinefit/common/output_set.h"
#include "test_util.h"

namespace kinefit {
namespace {

TEST(OutputSetCommit, FindsANanSplitByTheReadBlock) {
  const std::filesystem::path dir = testing::ScratchDir();
  OutputSet set(dir / "out", "test");
  // "nan" at bytes 2^20 - 2 .. 2^20: the first block ends inside it.
  WriteFileAtomic(set.staging() / "rows.csv", "x\n" + std::string((std::size_t(1) << 20) - 4, ',') + "nan\n");
  try {
    set.Commit();
    FAIL() << "a nan was committed";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("rows.csv:2: internal error: a non-finite number ('nan')"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "rows.csv"));
}

TEST(OutputSetCommit, ManifestHashesTheWholeLargeFile) {
  const std::filesystem::path dir = testing::ScratchDir();
  std::string text;
  for (int k = 0; k < 400000; ++k) text += std::to_string(k) + ",1.5e-3,info_" + std::to_string(k % 7) + "\n";
  ASSERT_GT(text.size(), std::size_t(3) << 20);  // several blocks
  {
    OutputSet set(dir / "out", "test");
    WriteFileAtomic(set.staging() / "big.csv", text);
    set.Commit();
  }
  const nlohmann::json m = nlohmann::json::parse(ReadFile(dir / "out" / "manifest.json"));
  ASSERT_EQ(m["files"].size(), 1u);
  EXPECT_EQ(m["files"][0]["bytes"], text.size());
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(Fnv1a64(text)));
  EXPECT_EQ(m["files"][0]["fnv1a64"], hex);
  EXPECT_EQ(Fnv1a64(text.substr(1000), Fnv1a64(text.substr(0, 1000))), Fnv1a64(text));
}

TEST(AtomicFileWriter, PiecesThenCommitElseNothing) {
  const std::filesystem::path dir = testing::ScratchDir();
  {
    AtomicFileWriter w(dir / "a.txt");
    w.Write("one ");
    w.Write("two\n");
    EXPECT_FALSE(std::filesystem::exists(dir / "a.txt"));
    w.Commit();
  }
  EXPECT_EQ(ReadFile(dir / "a.txt"), "one two\n");
  {
    AtomicFileWriter w(dir / "b.txt");
    w.Write("never committed");
  }
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 1) << "only a.txt";
}

}  // namespace
}  // namespace kinefit
