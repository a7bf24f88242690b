// The fault-injection suite (issue 20, docs/reliability.md): absurd and non-finite values
// in every input format, runs killed during every output stage, concurrent runs into one
// directory, memory and file-size limits, unusable output locations, FIFOs and symbolic
// link loops as inputs. Each case runs the kinefit binary as a user would and then checks
// the invariants of its output directory (fault_util.h: CheckOutputSet).
#include <gmock/gmock.h>
#include <sys/stat.h>

#include "faults/fault_util.h"
#include "kinefit/common/text.h"

namespace kinefit::faults {
namespace {

using ::testing::AnyOf;
using ::testing::HasSubstr;
using ::testing::Not;

constexpr int kPoorFrames = 4, kResource = 5;

class Faults : public ::testing::Test {
 protected:
  static fs::path base_;  // shared, read-only inputs: a synth trial (measurements.tsv, markers.trc)

  static void SetUpTestSuite() {
    base_ = fs::temp_directory_path() / ("kinefit_faults_" + std::to_string(getpid()));
    fs::remove_all(base_);
    fs::create_directories(base_);
    const Outcome r = RunKinefit({"synth", "--sensors", "v1-markers", "--rate", "50", "-o", (base_ / "data").string()}, base_ / "synth.log");
    ASSERT_EQ(r.code, 0) << r.output;
  }
  static void TearDownTestSuite() { fs::remove_all(base_); }

  void SetUp() override {
    dir_ = base_ / ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::create_directories(dir_);
  }

  fs::path data() const { return base_ / "data"; }
  fs::path trc() const { return base_ / "data" / "markers.trc"; }

  Outcome Ik(const fs::path& data, const fs::path& out, std::vector<std::string> extra = {}, const ChildOptions& o = {}) {
    std::vector<std::string> args{"ik", "--sensors", "v1-markers", "--data", data.string(), "-o", out.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return RunKinefit(args, dir_ / ("run" + std::to_string(++runs_) + ".log"), o);
  }

  // markers.trc with field `col` (0 = Frame#, 1 = Time, 2.. = X1 Y1 Z1 ...) of data row
  // `row` (0-based) set to `value`, for every row when row < 0.
  fs::path TrcWith(const std::string& name, int row, int col, const std::string& value) const {
    std::vector<std::string> lines;
    std::stringstream in(Slurp(trc()));
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    for (std::size_t i = 6; i < lines.size(); ++i) {
      if (row >= 0 && static_cast<int>(i - 6) != row) continue;
      auto fields = SplitEach(lines[i], '\t');
      std::string out;
      for (std::size_t k = 0; k < fields.size(); ++k) out += (k ? "\t" : "") + (static_cast<int>(k) == col ? value : std::string(fields[k]));
      lines[i] = out;
    }
    std::string text;
    for (const auto& l : lines) text += l + "\n";
    const fs::path p = dir_ / (name + ".trc");
    Spit(p, text);
    return p;
  }

  fs::path dir_;
  int runs_ = 0;
};
fs::path Faults::base_;

nlohmann::json Summary(const fs::path& out) { return nlohmann::json::parse(Slurp(out / "summary.json")); }

// --- Absurd and non-finite values in every input format ------------------------------

TEST_F(Faults, TrcCoordinateOf1e300mmIsDroppedNotPropagated) {
  for (const std::string value : {"1e300", "1e12", "-1e9"}) {
    const fs::path out = dir_ / ("out" + value);
    const Outcome r = Ik(TrcWith("huge" + value, 100, 2, value), out);
    EXPECT_THAT(r.code, AnyOf(0, kPoorFrames)) << r.output;
    EXPECT_THAT(r.output, HasSubstr("sensor 'Pelvis1': 1 sample(s) with a non-finite or absurd value")) << value;
    EXPECT_NE(CheckOutputSet(out), "");
    EXPECT_EQ(Summary(out)["frames"], 301);
    // The pelvis stays where the other markers put it.
    EXPECT_LT(Summary(out)["sensors"]["Pelvis2"]["max_error_m"].get<double>(), 0.01) << value;
  }
}

TEST_F(Faults, TrcNonFiniteTokensAreMissingSamples) {
  for (const std::string value : {"nan", "inf", "-inf", "1e400"}) {
    const fs::path out = dir_ / ("out" + value);
    const Outcome r = Ik(TrcWith("nonfinite" + value, 50, 4, value), out);
    EXPECT_FALSE(r.timed_out);
    EXPECT_TRUE(r.exited) << r.output;
    EXPECT_THAT(r.code, AnyOf(0, 1, kPoorFrames)) << value << ": " << r.output;
    if (r.code == 1) EXPECT_THAT(r.output, HasSubstr(value + ".trc:")) << "an input error names the file and line";
    CheckOutputSet(out);
  }
}

TEST_F(Faults, TsvAndTrcAgreeOnTheRangeOfAPosition) {
  // kinefit's own format refuses the file, naming the line; the lab file loses the sample.
  std::string tsv = Slurp(data() / "measurements.tsv");
  const std::string row = "0\tPelvis1\t1\t-0.115\t";
  ASSERT_NE(tsv.find(row), std::string::npos);
  tsv.replace(tsv.find(row), row.size(), "0\tPelvis1\t1\t-2e4\t");
  Spit(dir_ / "huge.tsv", tsv);
  const Outcome r = Ik(dir_ / "huge.tsv", dir_ / "out");
  EXPECT_EXIT_CODE(r, 1);
  EXPECT_THAT(r.output, HasSubstr("huge.tsv:22: field 4 = -2e4 m is not a position a body can have"));
  EXPECT_EQ(CheckOutputSet(dir_ / "out"), "");
  const Outcome t = Ik(TrcWith("huge", 0, 2, "-2e7"), dir_ / "out2");  // the same -2e4 m, in mm
  EXPECT_THAT(t.code, AnyOf(0, kPoorFrames)) << t.output;
  EXPECT_THAT(t.output, HasSubstr("treated as missing"));
}

TEST_F(Faults, AbsurdCoordinatesInC3dAndOpenSenseFiles) {
  // C3D: through kinefit convert, then a point set far away with the library writer's
  // own format (float32 mm); OpenSense: a quaternion of nan and one of 1e300.
  const fs::path c3d = dir_ / "trial.c3d";
  Outcome r = RunKinefit({"convert", trc().string(), c3d.string()}, dir_ / "convert.log");
  ASSERT_EQ(r.code, 0) << r.output;
  std::string bytes = Slurp(c3d);
  // The first point of the first frame is Pelvis1 = (-115, 55, 902.7) mm as float32.
  const float x = -115.0f;
  std::string pattern(reinterpret_cast<const char*>(&x), 4);
  const auto at = bytes.rfind(pattern);
  ASSERT_NE(at, std::string::npos);
  const float huge = 1e30f;
  bytes.replace(at, 4, std::string(reinterpret_cast<const char*>(&huge), 4));
  Spit(dir_ / "huge.c3d", bytes);
  r = Ik(dir_ / "huge.c3d", dir_ / "out_c3d");
  EXPECT_THAT(r.code, AnyOf(0, kPoorFrames)) << r.output;
  EXPECT_THAT(r.output, HasSubstr("treated as missing"));
  CheckOutputSet(dir_ / "out_c3d");

  ASSERT_EQ(RunKinefit({"synth", "--sensors", "v2-orientation", "--rate", "50", "-o", (dir_ / "imu").string()}, dir_ / "s.log").code, 0);
  r = RunKinefit({"convert", (dir_ / "imu").string(), (dir_ / "imu.sto").string()}, dir_ / "convert2.log");
  ASSERT_EQ(r.code, 0) << r.output;
  std::vector<std::string> lines;
  std::stringstream in(Slurp(dir_ / "imu.sto"));
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  const auto header_end = std::find(lines.begin(), lines.end(), "endheader") - lines.begin();
  ASSERT_LT(header_end + 12, static_cast<long>(lines.size()));
  for (const auto& [row, value] : std::vector<std::pair<int, std::string>>{{5, "nan,0,0,0"}, {9, "1e300,0,0,0"}}) {
    std::string& l = lines[static_cast<std::size_t>(header_end + 2 + row)];
    const auto tab = l.find('\t'), tab2 = l.find('\t', tab + 1);
    l = l.substr(0, tab + 1) + value + l.substr(tab2);
  }
  std::string text;
  for (const auto& l : lines) text += l + "\n";
  Spit(dir_ / "bad.sto", text);
  r = RunKinefit({"ik", "--sensors", "v2-orientation", "--allow-underdetermined", "--data", (dir_ / "bad.sto").string(), "-o",
           (dir_ / "out_sto").string()},
          dir_ / "ik_sto.log");
  EXPECT_TRUE(r.exited) << r.output;
  EXPECT_THAT(r.code, AnyOf(0, 1, kPoorFrames)) << r.output;
  if (r.code == 1) EXPECT_THAT(r.output, HasSubstr("bad.sto"));
  CheckOutputSet(dir_ / "out_sto");
}

TEST_F(Faults, AbsurdValuesInAReferenceMotion) {
  std::string mot = Slurp(data() / "truth.mot");
  const auto row = mot.find("\n0.1\t");  // the sixth frame at 50 Hz
  ASSERT_NE(row, std::string::npos);
  for (const std::string value : {"1e300", "nan", "-1e400"}) {
    std::string text = mot;
    const auto cell = text.find('\t', row + 1);
    text.replace(cell + 1, text.find('\t', cell + 1) - cell - 1, value);
    Spit(dir_ / "ref.mot", text);
    const fs::path out = dir_ / ("out" + value);
    const Outcome r = Ik(data(), out, {"--reference", (dir_ / "ref.mot").string()});
    EXPECT_TRUE(r.exited) << r.output;
    EXPECT_THAT(r.code, AnyOf(0, 1)) << value << ": " << r.output;
    if (r.code == 1) EXPECT_THAT(r.output, HasSubstr("ref.mot:"));
    CheckOutputSet(out);
  }
}

TEST_F(Faults, WeightsSigmaOf1e300IsRefusedWithItsLine) {
  Spit(dir_ / "w.yaml", "default:\n  position_sigma_mm: 1e-300\n");
  const Outcome r = Ik(data(), dir_ / "out", {"--weights", (dir_ / "w.yaml").string()});
  EXPECT_EXIT_CODE(r, 1);
  EXPECT_THAT(r.output, HasSubstr("w.yaml:2: position_sigma_mm must be a number from 0.001 to 10000, got '1e-300'"));
  EXPECT_EQ(CheckOutputSet(dir_ / "out"), "");
}

TEST_F(Faults, OptionsOutsideTheirPhysicalRange) {
  for (const std::vector<std::string> bad : {std::vector<std::string>{"--rate", "0"}, {"--rate", "1e7"}, {"--rate", "nan"},
                                             {"--smooth", "inf"}, {"--fill-gaps", "-1"}}) {
    const Outcome r = Ik(data(), dir_ / "out", bad);
    EXPECT_EXIT_CODE(r, 2);
    EXPECT_THAT(r.output, HasSubstr("is not a number from")) << bad[0] << " " << bad[1];
  }
  Outcome r = Ik(data(), dir_ / "out", {"--rate", "0.1"});
  EXPECT_EXIT_CODE(r, 1);
  EXPECT_THAT(r.output, HasSubstr("--rate 0.1 Hz gives 1 frame over the trial's 6 s: give at least"));
  r = Ik(data(), dir_ / "out", {"--lock", "LKnee:1111111111111111111"});
  EXPECT_EXIT_CODE(r, 1);
  EXPECT_THAT(r.output, HasSubstr("axis 1 is given twice"));
  r = RunKinefit({"synth", "--rate", "0.1", "-o", (dir_ / "synth").string()}, dir_ / "synth.log");
  EXPECT_EXIT_CODE(r, 2);
  EXPECT_FALSE(fs::exists(dir_ / "synth")) << "nothing written";
  EXPECT_EQ(CheckOutputSet(dir_ / "out"), "");
}

// --- Results that do not fit their data are flagged ---------------------------------

TEST_F(Faults, AllMarkersAtTheOriginAreFlaggedPoor) {
  std::string text = Slurp(trc());
  {
    std::vector<std::string> lines;
    std::stringstream in(text);
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    text.clear();
    for (std::size_t i = 0; i < lines.size(); ++i) {
      if (i >= 6 && !lines[i].empty()) {
        auto f = SplitEach(lines[i], '\t');
        std::string row = std::string(f[0]) + "\t" + std::string(f[1]);
        for (std::size_t k = 2; k < f.size(); ++k) row += "\t0";
        lines[i] = row;
      }
      text += lines[i] + "\n";
    }
  }
  Spit(dir_ / "zeros.trc", text);
  const Outcome r = Ik(dir_ / "zeros.trc", dir_ / "out");
  EXPECT_EXIT_CODE(r, kPoorFrames);
  EXPECT_THAT(r.output, HasSubstr("fit their data poorly"));
  const auto s = Summary(dir_ / "out");
  EXPECT_EQ(s["failed_frames"].get<int>() + s["poor_frames"].get<int>(), 301) << s.dump();
  EXPECT_NE(CheckOutputSet(dir_ / "out"), "");
}

TEST_F(Faults, SwappedThighMarkersFromThreeSecondsAreFlaggedPoor) {
  std::string tsv = Slurp(data() / "measurements.tsv"), out;
  std::stringstream in(tsv);
  for (std::string l; std::getline(in, l);) {
    const auto f = SplitEach(l, '\t');
    if (f.size() > 3 && ParseDouble(f[0]) && *ParseDouble(f[0]) >= 3.0 - 1e-9) {
      if (f[1] == "LThigh1") l.replace(l.find("LThigh1"), 7, "LThigh2");
      else if (f[1] == "LThigh2") l.replace(l.find("LThigh2"), 7, "LThigh1");
    }
    out += l + "\n";
  }
  Spit(dir_ / "swapped.tsv", out);
  const Outcome r = Ik(dir_ / "swapped.tsv", dir_ / "out");
  EXPECT_EXIT_CODE(r, kPoorFrames);
  const auto s = Summary(dir_ / "out");
  // 151 frames from 3 s to 6 s at 50 Hz; the ones before fit.
  EXPECT_GE(s["poor_frames"].get<int>() + s["failed_frames"].get<int>(), 140) << s.dump();
  EXPECT_LE(s["poor_frames"].get<int>() + s["failed_frames"].get<int>(), 151) << s.dump();
  EXPECT_NE(Slurp(dir_ / "out" / "frames.csv").find(",poor,"), std::string::npos);
}

// --- Interrupted and concurrent runs -------------------------------------------------

TEST_F(Faults, KilledDuringEveryOutputStageLeavesThePreviousSetIntact) {
  const fs::path out = dir_ / "out";
  Outcome first = Ik(data(), out);
  ASSERT_EQ(first.code, 0) << first.output;
  const std::string good = CheckOutputSet(out);
  ASSERT_NE(good, "");
  const std::string good_angles = Slurp(out / "joint_angles.mot");
  // From before the solve to the end of the report and the commit (a run takes ~0.5 s).
  for (const long ms : {1L, 10L, 30L, 60L, 100L, 150L, 200L, 300L, 450L, 700L}) {
    ChildOptions o;
    o.kill_after_ms = ms;
    const Outcome r = Ik(data(), out, {"--smooth", "0.5"}, o);
    const std::string now = CheckOutputSet(out);
    if (now == good) {
      EXPECT_EQ(Slurp(out / "joint_angles.mot"), good_angles) << "killed at " << ms << " ms";
    } else {  // killed after its commit: the new set is complete (CheckOutputSet)
      EXPECT_NE(now, "") << "killed at " << ms << " ms: the previous set is gone\n" << r.output;
    }
  }
  // The next run clears what killed runs left beside the directory.
  ASSERT_EQ(Ik(data(), out).code, 0);
  EXPECT_NE(CheckOutputSet(out), "");
  EXPECT_EQ(StagingLeftovers(out), 0);
}

TEST_F(Faults, SecondConcurrentRunFailsWithAMessage) {
  const fs::path out = dir_ / "out";
  // A runs a few times longer than usual (4x the frames); B starts once A holds the lock.
  const Child a = Start({"ik", "--sensors", "v1-markers", "--smooth", "0.5", "--rate", "200", "--data", data().string(), "-o",
                         out.string()},
                        dir_ / "a.log");
  const std::string note = "pid " + std::to_string(a.pid) + ",";
  for (int i = 0; i < 20000 && Slurp(out / ".kinefit.lock").rfind(note, 0) != 0; ++i) {
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  const Child b = Start({"ik", "--sensors", "v1-markers", "--data", data().string(), "-o", out.string()}, dir_ / "b.log");
  const Outcome ra = Wait(a), rb = Wait(b);
  EXPECT_EXIT_CODE(ra, 0);
  EXPECT_EXIT_CODE(rb, kResource);
  EXPECT_THAT(rb.output, HasSubstr("another kinefit run is writing this output directory"));
  EXPECT_NE(CheckOutputSet(out), "");
  EXPECT_EQ(Summary(out)["frames"], 1201);
}

TEST_F(Faults, NoReportRemovesThePreviousReport) {
  const fs::path out = dir_ / "out";
  ASSERT_EQ(Ik(data(), out).code, 0);
  ASSERT_TRUE(fs::exists(out / "report.html"));
  Spit(out / "notes.txt", "mine\n");  // a file no run wrote is carried over
  const Outcome r = Ik(data(), out, {"--no-report"});
  EXPECT_EXIT_CODE(r, 0);
  EXPECT_FALSE(fs::exists(out / "report.html"));
  EXPECT_EQ(Slurp(out / "notes.txt"), "mine\n");
  const std::string run_id = CheckOutputSet(out, {"notes.txt"});
  EXPECT_NE(run_id, "");
  // `kinefit report DIR` adds its page to the set (and the next run removes it again).
  EXPECT_EXIT_CODE(RunKinefit({"report", out.string()}, dir_ / "report.log"), 0);
  EXPECT_EQ(CheckOutputSet(out, {"notes.txt"}), run_id);
  EXPECT_TRUE(fs::exists(out / "report.html"));
  EXPECT_EXIT_CODE(Ik(data(), out, {"--no-report"}), 0);
  EXPECT_FALSE(fs::exists(out / "report.html"));
}

TEST_F(Faults, InputsInsideTheSetTheRunReplacesAreRefused) {
  const fs::path out = dir_ / "out";
  ASSERT_EQ(RunKinefit({"synth", "-o", out.string()}, dir_ / "s.log").code, 0);
  const Outcome r = Ik(out, out);
  EXPECT_EXIT_CODE(r, 1);
  EXPECT_THAT(r.output, HasSubstr("is the output directory, which this run replaces"));
  EXPECT_TRUE(fs::exists(out / "measurements.tsv"));
}

TEST_F(Faults, RunWithSeveralTrialsIsOneSetAndLosesItsStaleTrials) {
  // Calibration and every trial's outputs are one set; a later run with one trial leaves
  // none of the earlier trial directories behind.
  ASSERT_EQ(RunKinefit({"synth", "--model", "virtual-subject", "--motion", "calib-all", "--rate", "25", "-o", (dir_ / "all").string()}, dir_ / "a.log").code, 0);
  ASSERT_EQ(RunKinefit({"synth", "--model", "virtual-subject", "--rate", "25", "-o", (dir_ / "t1").string()}, dir_ / "b.log").code, 0);
  fs::copy(dir_ / "t1", dir_ / "t2");
  const fs::path out = dir_ / "out";
  const std::vector<std::string> run{"run", "--sensors", "v3-clusters", "--calibration", (dir_ / "all").string(), "--no-report", "-o",
                                     out.string(), "--data", (dir_ / "t1").string()};
  std::vector<std::string> two = run;
  two.push_back((dir_ / "t2").string());
  Outcome r = RunKinefit(two, dir_ / "run2.log");
  EXPECT_EXIT_CODE(r, 0);
  EXPECT_NE(CheckOutputSet(out), "");
  EXPECT_TRUE(fs::exists(out / "t2" / "summary.json"));
  r = RunKinefit(run, dir_ / "run1.log");
  EXPECT_EXIT_CODE(r, 0);
  EXPECT_NE(CheckOutputSet(out), "");
  EXPECT_TRUE(fs::exists(out / "summary.json"));
  EXPECT_FALSE(fs::exists(out / "t1"));
  EXPECT_FALSE(fs::exists(out / "t2"));
}

TEST_F(Faults, AFailedFirstRunLeavesNoDirectory) {
  const Outcome r = Ik(data(), dir_ / "new" / "out", {"--rate", "0.1"});
  EXPECT_EXIT_CODE(r, 1);
  EXPECT_FALSE(fs::exists(dir_ / "new" / "out"));
  EXPECT_EQ(StagingLeftovers(dir_ / "new" / "out"), 0);
}

// --- Resource limits -----------------------------------------------------------------

TEST_F(Faults, OutOfMemoryNamesTheStageAndKeepsThePreviousSet) {
  const fs::path out = dir_ / "out";
  ASSERT_EQ(Ik(data(), out, {"--no-report"}).code, 0);
  const std::string good = CheckOutputSet(out);
  ChildOptions o;
  o.address_space_bytes = 100ull << 20;
  if (RunKinefit({"--version"}, dir_ / "v.log", o).code != 0) GTEST_SKIP() << "this build cannot run under ulimit -v (sanitizers)";
  // 6 s at 9 kHz: 54001 frames, some 300 MB of measurements and results.
  const Outcome r = Ik(data(), out, {"--rate", "9000"}, o);
  EXPECT_EXIT_CODE(r, kResource);
  EXPECT_THAT(r.output, HasSubstr("out of memory while"));
  EXPECT_EQ(CheckOutputSet(out), good);
}

TEST_F(Faults, FileSizeLimitFailsTheWriteAndKeepsThePreviousSet) {
  const fs::path out = dir_ / "out";
  ASSERT_EQ(Ik(data(), out, {"--no-report"}).code, 0);
  const std::string good = CheckOutputSet(out);
  ChildOptions o;
  o.file_size_bytes = 64 << 10;  // segment_poses.csv is ~190 KB
  const Outcome r = Ik(data(), out, {"--no-report"}, o);
  EXPECT_EXIT_CODE(r, kResource);
  EXPECT_THAT(r.output, HasSubstr("File too large"));
  EXPECT_EQ(CheckOutputSet(out), good);
  EXPECT_EQ(StagingLeftovers(out), 0) << "a failed run removes its staging directory";
}

// `run`: one set for calibration and tracking; a file-size limit fails it with exit 5 and
// keeps the previous set; its messages name the final paths, never the staging directory.
TEST_F(Faults, RunUnderAFileSizeLimitKeepsThePreviousSetAndNamesFinalPaths) {
  ASSERT_EQ(RunKinefit({"synth", "--model", "virtual-subject", "--motion", "calib-all", "--rate", "25", "-o", (dir_ / "all").string()}, dir_ / "a.log").code, 0);
  ASSERT_EQ(RunKinefit({"synth", "--model", "virtual-subject", "--rate", "25", "-o", (dir_ / "t1").string()}, dir_ / "b.log").code, 0);
  const fs::path out = dir_ / "out";
  const std::vector<std::string> run{"run", "--sensors", "v3-clusters", "--calibration", (dir_ / "all").string(), "--no-report", "-o",
                                     out.string(), "--data", (dir_ / "t1").string()};
  Outcome r = RunKinefit(run, dir_ / "run1.log");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("wrote " + (out / "subject.yaml").string() + "\n"));
  EXPECT_THAT(r.output, HasSubstr("wrote " + (out / "calibration.json").string() + "\n"));
  EXPECT_THAT(r.output, Not(HasSubstr(".tmp"))) << "a staging path was printed";
  const std::string good = CheckOutputSet(out);
  ChildOptions o;
  o.file_size_bytes = 16 << 10;  // far below segment_poses.csv (~190 KB)
  r = RunKinefit(run, dir_ / "run2.log", o);
  EXPECT_EXIT_CODE(r, kResource);
  EXPECT_THAT(r.output, HasSubstr("File too large"));
  EXPECT_EQ(CheckOutputSet(out), good);
  EXPECT_EQ(StagingLeftovers(out), 0);
}

TEST_F(Faults, CalibrateRefusesAnUnwritableOutputBeforeSolving) {
  ASSERT_EQ(RunKinefit({"synth", "--model", "virtual-subject", "--motion", "calib-all", "--rate", "25", "-o", (dir_ / "all").string()}, dir_ / "a.log").code, 0);
  const std::vector<std::string> base{"calibrate", "--sensors", "v3-clusters", "--data", (dir_ / "all").string()};
  for (const auto& [option, path] : {std::pair{"-o", "/proc/kinefit-cannot-write/subject.yaml"}, std::pair{"-o", ""},
                                     std::pair{"--json", "/proc/kinefit-cannot-write/calibration.json"}}) {
    std::vector<std::string> args = base;
    if (std::string(option) == "--json") args.insert(args.end(), {"-o", (dir_ / "subject.yaml").string()});
    args.insert(args.end(), {option, path});
    const Outcome r = RunKinefit(args, dir_ / "c.log");
    EXPECT_EXIT_CODE(r, 1);
    EXPECT_THAT(r.output, AnyOf(HasSubstr("cannot write into"), HasSubstr("is an empty string"))) << option << " " << path;
    EXPECT_THAT(r.output, Not(HasSubstr("Calibration of model"))) << "the calibration ran before the output was checked";
    EXPECT_FALSE(fs::exists(dir_ / "subject.yaml"));
  }
  fs::create_directories(dir_ / "adir");
  const Outcome r = RunKinefit({"calibrate", "--sensors", "v3-clusters", "--data", (dir_ / "all").string(), "-o", (dir_ / "adir").string()}, dir_ / "d.log");
  EXPECT_EXIT_CODE(r, 1);
  EXPECT_THAT(r.output, HasSubstr("is a directory"));
}

TEST_F(Faults, UnwritableOutputLocationFailsBeforeTheSolve) {
  Outcome r = Ik(data(), "/proc/kinefit-cannot-write/out");
  EXPECT_EXIT_CODE(r, 1);
  EXPECT_THAT(r.output, HasSubstr("cannot use as the output directory"));
  EXPECT_THAT(r.output, Not(HasSubstr("IK (lm solver)")));
  r = Ik(data(), "");
  EXPECT_EXIT_CODE(r, 1);
  EXPECT_THAT(r.output, HasSubstr("the output directory is an empty string"));
  ChildOptions here;  // run from inside the would-be output directory (never the build tree)
  here.cwd = dir_ / "cwd";
  fs::create_directories(here.cwd / "sub");
  r = Ik(data(), here.cwd, {}, here);
  EXPECT_EXIT_CODE(r, 1);
  EXPECT_THAT(r.output, HasSubstr("is the current directory or holds it"));
  here.cwd = here.cwd / "sub";
  r = Ik(data(), "..", {}, here);
  EXPECT_EXIT_CODE(r, 1);
  EXPECT_THAT(r.output, HasSubstr("is the current directory or holds it"));
  if (geteuid() != 0) {  // root writes anywhere: the mode bits prove nothing then
    const fs::path ro = dir_ / "ro";
    fs::create_directories(ro / "out");
    chmod((ro / "out").c_str(), 0555);
    r = Ik(data(), ro / "out");
    EXPECT_EXIT_CODE(r, 1);
    EXPECT_THAT(r.output, Not(HasSubstr("IK (lm solver)")));
    chmod((ro / "out").c_str(), 0755);
  }
}

// --- Inputs that are not files -------------------------------------------------------

TEST_F(Faults, FifoAsDataFailsAtOnce) {
  const fs::path fifo = dir_ / "trial.trc";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0644), 0);
  ChildOptions o;
  o.timeout_s = 20;
  const Outcome r = Ik(fifo, dir_ / "out", {}, o);
  EXPECT_EXIT_CODE(r, 1);
  EXPECT_THAT(r.output, HasSubstr("is a FIFO (named pipe)"));
  // As a model, a sensor set and a weights file too.
  for (const std::string option : {"--model", "--weights"}) {
    const Outcome m = RunKinefit({"ik", "--sensors", "v1-markers", option, fifo.string(), "--data", data().string(), "-o",
                           (dir_ / "out").string()},
                          dir_ / "m.log", o);
    EXPECT_EXIT_CODE(m, 1);
  }
}

TEST_F(Faults, SymlinkLoopsAsInputs) {
  fs::create_symlink(dir_ / "b.trc", dir_ / "a.trc");
  fs::create_symlink(dir_ / "a.trc", dir_ / "b.trc");
  Outcome r = Ik(dir_ / "a.trc", dir_ / "out");
  EXPECT_EXIT_CODE(r, 1);
  EXPECT_THAT(r.output, HasSubstr("a loop of symbolic links"));
  r = RunKinefit({"ik", "--model", (dir_ / "a.trc").string(), "--sensors", "v1-markers", "--data", data().string(), "-o",
           (dir_ / "out").string()},
          dir_ / "m.log");
  EXPECT_EXIT_CODE(r, 1);
  r = Ik(data(), dir_ / "out", {"--reference", (dir_ / "a.trc").string()});
  EXPECT_EXIT_CODE(r, 1);
  EXPECT_EQ(CheckOutputSet(dir_ / "out"), "");
}

// --- Names the outputs cannot hold ---------------------------------------------------

TEST_F(Faults, SensorNamesWithCommasOrTabsAreRefused) {
  for (const std::string name : {"\"L,Foot\"", "\"L\\tFoot\"", "'Q\"uote'"}) {
    Spit(dir_ / "s.yaml", "kinefit_sensors: 1\nsensors:\n  - {name: " + name +
                               ", type: position, segment: Pelvis, position: [0, 0, 0]}\n");
    const Outcome r = RunKinefit({"ik", "--sensors", (dir_ / "s.yaml").string(), "--data", data().string(), "-o", (dir_ / "out").string()},
                          dir_ / "names.log");
    EXPECT_EXIT_CODE(r, 1);
    EXPECT_THAT(r.output, HasSubstr("that the output files cannot hold")) << name;
  }
}

}  // namespace
}  // namespace kinefit::faults
