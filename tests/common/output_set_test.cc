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

// Commits `text` as `name` in a new set (AllowNaNRows for it when `nan_rows`); the error
// message when the commit refuses it, else "".
std::string CommitRefusal(const std::filesystem::path& dir, const std::string& name, const std::string& text, bool nan_rows) {
  OutputSet set(dir, "test");
  WriteFileAtomic(set.staging() / name, text);
  if (nan_rows) set.AllowNaNRows(set.staging() / name);
  try {
    set.Commit();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// Command lines and paths may hold "nan" as a word (ik --fill nan, a folder named nan):
// '#' lines, quoted strings and a .mot header are not numbers; the numbers still are checked.
TEST(OutputSetCommit, WordsAreNotNumbers) {
  const std::filesystem::path dir = testing::ScratchDir();
  EXPECT_EQ(CommitRefusal(dir / "a", "rows.csv", "# kinefit run x; provenance: {\"command\":\"kinefit ik --fill nan\"}\ntime,a\n0,1\n", false), "");
  EXPECT_EQ(CommitRefusal(dir / "b", "summary.json", "{\"data\": \"/data/nan/inf.trc\", \"q\": \"a \\\" nan\"}\n", false), "");
  const std::string mot = "kinefit joint angles\nkinefit_command=kinefit ik --fill nan\nendheader\ntime\ta\n0\t1\n";
  EXPECT_EQ(CommitRefusal(dir / "c", "joint_angles.mot", mot, false), "");
  EXPECT_NE(CommitRefusal(dir / "d", "joint_angles.mot", mot + "0.1\tnan\n", false).find("joint_angles.mot:6: internal error"), std::string::npos);
  EXPECT_NE(CommitRefusal(dir / "g", "headerless.sto", "time\ta\n0\t1\n0.1\tinf\n", false).find("headerless.sto:3: internal error"),
            std::string::npos);
  EXPECT_NE(CommitRefusal(dir / "e", "summary.json", "{\"x\": nan}\n", false).find("summary.json:1: internal error"), std::string::npos);
  EXPECT_NE(CommitRefusal(dir / "f", "rows.csv", "time,a\n0,\"x\",inf\n", false).find("('inf')"), std::string::npos);
}

// AllowNaNRows lets through rows of a finite time and NaN in every other cell (ik --fill
// nan), in the file named only; a partly NaN row or a NaN time is still refused.
TEST(OutputSetCommit, NaNRowsOnlyWhereAllowedAndWhole) {
  const std::filesystem::path dir = testing::ScratchDir();
  const std::string rows = "time,a,b\n0,1,2\n0.02,NaN,NaN\n0.04,1,2\n";
  EXPECT_EQ(CommitRefusal(dir / "a", "joint_angles.csv", rows, true), "");
  EXPECT_EQ(CommitRefusal(dir / "b", "joint_angles.mot", "x\nendheader\ntime\ta\tb\n0\tNaN\tNaN\n", true), "");
  EXPECT_NE(CommitRefusal(dir / "c", "joint_angles.csv", rows, false).find("joint_angles.csv:3: internal error: a non-finite number ('NaN')"),
            std::string::npos);
  EXPECT_NE(CommitRefusal(dir / "d", "joint_angles.csv", "time,a,b\n0.02,1,NaN\n", true).find(":2: internal error"), std::string::npos);
  EXPECT_NE(CommitRefusal(dir / "e", "joint_angles.csv", "time,a,b\nNaN,NaN,NaN\n", true).find(":2: internal error"), std::string::npos);
  EXPECT_NE(CommitRefusal(dir / "f", "joint_angles.csv", "time,a,b\n0.02,NaN,NaN,\n", true).find(":2: internal error"), std::string::npos);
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
