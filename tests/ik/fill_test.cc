// `ik --fill hold|nan` (results/outputs.h FillPolicy): the rows of frames flagged failed or
// under-determined, on a synthetic trial whose right foot loses both markers for 0.4 s
// (ground truth from forward kinematics of the reference motion); the output set lets NaN
// through only in those rows of the angle and pose files; every CSV starts with the run's
// provenance line.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/common/output_set.h"
#include "kinefit/common/text.h"
#include "kinefit/io/sto.h"
#include "kinefit/math/units.h"
#include "kinefit/model/model_file.h"
#include "kinefit/results/sinks.h"
#include "kinefit/synth/synth.h"
#include "test_util.h"

namespace kinefit {
namespace {

constexpr double kGapBegin_s = 1.6, kGapEnd_s = 2.0;  // while the subject sits down

struct Csv {
  std::string comment;  // the provenance line
  std::vector<std::string> header, lines;
  std::vector<std::vector<std::string>> rows;
  int Column(const std::string& name) const {
    for (std::size_t c = 0; c < header.size(); ++c) {
      if (header[c] == name) return static_cast<int>(c);
    }
    return -1;
  }
};

Csv ReadCsv(const std::filesystem::path& path) {
  Csv csv;
  std::istringstream in(ReadFile(path));
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    for (auto c : SplitEach(line, ',')) cells.emplace_back(c);
    if (line.starts_with('#')) {
      EXPECT_TRUE(csv.comment.empty() && csv.header.empty()) << path << ": a comment line after the first line";
      csv.comment = line;
    } else if (csv.header.empty()) {
      csv.header = std::move(cells);
    } else {
      csv.lines.push_back(line);
      csv.rows.push_back(std::move(cells));
    }
  }
  return csv;
}

struct Trial {
  Model model = LoadModel("lower-limb", "v1-markers");
  SynthResult data;
  Eigen::MatrixXd truth;  // per frame, joint_angles.csv's columns: radians, metres
  Trial() {
    SynthOptions so;
    so.dropouts = {{"RFoot1", kGapBegin_s, kGapEnd_s}, {"RFoot2", kGapBegin_s, kGapEnd_s}};
    data = Synthesize(model, SampleBuiltinMotion("sit-down", model, 50.0), so);
    std::vector<State> states;
    for (std::size_t f = 0; f < data.measurements.num_frames(); ++f) states.push_back(StateFromCurves(model, data.truth, f));
    truth = AngleRows(model, AngleColumnsFor(model, AngleConvention::kClinical), states);
  }
  bool InGap(double t) const { return t >= kGapBegin_s - 1e-9 && t <= kGapEnd_s + 1e-9; }
};

RunInfo Info(FillPolicy fill) {
  RunInfo info;
  info.run_id = "fill-test";
  info.model_name = "lower-limb";
  info.fill = fill;
  info.provenance = {{"version", "test"}, {"options", {{"fill", fill == FillPolicy::kNaN ? "nan" : "hold"}}}};
  return info;
}

// Tracks the trial into a new output set at `dir` and commits it.
void TrackAndCommit(const Trial& t, const std::filesystem::path& dir, FillPolicy fill, bool allow_nan_rows) {
  OutputSet set(dir, "ik");
  TrackToFiles(set.staging(), t.model, t.data.measurements, {}, Info(fill), nullptr);
  if (allow_nan_rows) {
    for (const char* name : kNaNRowFiles) set.AllowNaNRows(set.staging() / name);
  }
  set.Commit();
}

bool IsNaNCell(const std::string& cell) { return cell == "NaN"; }

TEST(FillPolicy, FlaggedFramesAreHeldOrWrittenAsNaN) {
  const Trial t;
  const std::filesystem::path dir = testing::ScratchDir();
  TrackAndCommit(t, dir / "hold", FillPolicy::kHold, false);  // hold writes no NaN: no exemption needed
  TrackAndCommit(t, dir / "nan", FillPolicy::kNaN, true);

  // frames.csv says which rows were filled: exactly the frames of the gap (the right foot
  // without markers: under-determined), in both runs.
  const Csv frames = ReadCsv(dir / "hold" / "frames.csv"), frames_nan = ReadCsv(dir / "nan" / "frames.csv");
  const int filled = frames.Column("filled"), under = frames.Column("underdetermined"), failed = frames.Column("failed");
  ASSERT_GE(filled, 0);
  ASSERT_EQ(frames.rows.size(), t.data.measurements.num_frames());
  ASSERT_EQ(frames_nan.rows.size(), frames.rows.size());
  std::vector<bool> is_filled;
  int in_gap = 0;
  for (std::size_t f = 0; f < frames.rows.size(); ++f) {
    const double time = *ParseDouble(frames.rows[f][0]);
    is_filled.push_back(frames.rows[f][static_cast<std::size_t>(filled)] == "1");
    EXPECT_EQ(is_filled.back(), t.InGap(time)) << "t = " << time;
    EXPECT_EQ(is_filled.back(), frames.rows[f][static_cast<std::size_t>(under)] == "1" ||
                                    frames.rows[f][static_cast<std::size_t>(failed)] == "1");
    EXPECT_EQ(frames_nan.rows[f][static_cast<std::size_t>(filled)], frames.rows[f][static_cast<std::size_t>(filled)]);
    in_gap += t.InGap(time);
  }
  EXPECT_EQ(in_gap, 21);  // 1.6 s to 2.0 s at 50 Hz, both ends included

  // hold: every row finite; the knee, whose shank markers stayed, matches the truth in the
  // gap too, and the right ankle (no foot marker) is carried by the constant-velocity
  // prior: on the line through the last two frames before the gap (measured within
  // 0.003°; the truth, bending on, is up to 0.9° away at the gap's end).
  const Csv hold = ReadCsv(dir / "hold" / "joint_angles.csv");
  ASSERT_EQ(hold.rows.size(), frames.rows.size());
  const int knee = hold.Column("knee_angle_r"), ankle = hold.Column("ankle_angle_r");
  ASSERT_GE(knee, 1);
  ASSERT_GE(ankle, 1);
  double t1 = 0.0, t2 = 0.0, ankle1_deg = 0.0, ankle2_deg = 0.0;  // the last two frames with foot markers
  for (std::size_t f = 0; f < hold.rows.size(); ++f) {
    const auto fi = static_cast<Eigen::Index>(f);
    for (const std::string& cell : hold.rows[f]) EXPECT_TRUE(std::isfinite(*ParseDouble(cell))) << hold.lines[f];
    const double knee_deg = *ParseDouble(hold.rows[f][static_cast<std::size_t>(knee)]);
    EXPECT_NEAR(knee_deg, t.truth(fi, knee - 1) * kDegPerRad, 1e-3) << hold.lines[f];
    const double ankle_deg = *ParseDouble(hold.rows[f][static_cast<std::size_t>(ankle)]);
    const double time = *ParseDouble(hold.rows[f][0]);
    if (!is_filled[f]) {
      EXPECT_NEAR(ankle_deg, t.truth(fi, ankle - 1) * kDegPerRad, 1e-3) << hold.lines[f];
      t1 = t2, ankle1_deg = ankle2_deg, t2 = time, ankle2_deg = ankle_deg;
    } else {
      const double line_deg = ankle2_deg + (ankle2_deg - ankle1_deg) / (t2 - t1) * (time - t2);
      EXPECT_NEAR(ankle_deg, line_deg, 0.05) << "held: " << hold.lines[f];
    }
  }

  // nan: the filled rows hold NaN in every column but time, in the angle and pose files
  // (the .mot reads back as such); every other row is the hold run's, byte for byte.
  for (const char* name : {"joint_angles.csv", "segment_poses.csv"}) {
    const Csv a = ReadCsv(dir / "hold" / name), b = ReadCsv(dir / "nan" / name);
    ASSERT_EQ(b.rows.size(), a.rows.size()) << name;
    for (std::size_t f = 0; f < a.rows.size(); ++f) {
      ASSERT_EQ(b.rows[f].size(), a.rows[f].size()) << name;
      EXPECT_EQ(b.rows[f][0], a.rows[f][0]) << name;  // the time
      if (!is_filled[f]) {
        EXPECT_EQ(b.lines[f], a.lines[f]) << name;
        continue;
      }
      for (std::size_t c = 1; c < b.rows[f].size(); ++c) EXPECT_TRUE(IsNaNCell(b.rows[f][c])) << name << ": " << b.lines[f];
    }
  }
  const io::NumericTable mot = io::ReadSto(dir / "nan" / "joint_angles.mot");
  const io::NumericTable mot_hold = io::ReadSto(dir / "hold" / "joint_angles.mot");
  ASSERT_EQ(mot.time_s.size(), is_filled.size());
  for (std::size_t f = 0; f < is_filled.size(); ++f) {
    const auto fi = static_cast<Eigen::Index>(f);
    if (is_filled[f]) EXPECT_TRUE(mot.values.row(fi).array().isNaN().all()) << mot.time_s[f];
    else EXPECT_EQ(mot.values.row(fi), mot_hold.values.row(fi)) << mot.time_s[f];
  }
  // sensor_errors.csv and frames.csv stay NaN-free (empty cells where a sensor had no sample).
  for (const char* name : {"sensor_errors.csv", "frames.csv", "summary.json"}) {
    EXPECT_EQ(ReadFile(dir / "nan" / name).find("NaN"), std::string::npos) << name;
  }
  EXPECT_EQ(nlohmann::json::parse(ReadFile(dir / "nan" / "summary.json"))["fill"], "nan");
  EXPECT_EQ(nlohmann::json::parse(ReadFile(dir / "hold" / "summary.json"))["fill"], "hold");
}

TEST(FillPolicy, NaNRowsAreRefusedWithoutTheExemption) {
  const Trial t;
  const std::filesystem::path dir = testing::ScratchDir();
  try {
    TrackAndCommit(t, dir / "out", FillPolicy::kNaN, false);
    FAIL() << "NaN rows were committed without OutputSet::AllowNaNRows";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("non-finite number ('NaN')"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "joint_angles.csv"));
}

TEST(Provenance, EveryCsvStartsWithTheRunAndItsProvenance) {
  const Trial t;
  const std::filesystem::path dir = testing::ScratchDir();
  TrackToFiles(dir, t.model, t.data.measurements, {}, Info(FillPolicy::kHold), nullptr);
  for (const char* name : {"joint_angles.csv", "segment_poses.csv", "sensor_errors.csv", "frames.csv"}) {
    const Csv csv = ReadCsv(dir / name);
    const std::string prefix = "# kinefit run fill-test; provenance: ";
    ASSERT_TRUE(csv.comment.starts_with(prefix)) << name << ": " << csv.comment;
    const nlohmann::json p = nlohmann::json::parse(csv.comment.substr(prefix.size()));
    EXPECT_EQ(p["version"], "test") << name;
    EXPECT_EQ(p["options"]["fill"], "hold") << name;
    EXPECT_EQ(csv.header.at(0), "time") << name;
    EXPECT_EQ(csv.rows.size(), t.data.measurements.num_frames()) << name;
  }
}

TEST(TrackingProgress, ReportsEveryNFramesUpToTheTotal) {
  const Trial t;
  const std::filesystem::path dir = testing::ScratchDir();
  std::vector<std::pair<std::size_t, std::size_t>> calls;
  TrackingProgress progress;
  progress.every_frames = 7;
  progress.report = [&](std::size_t done, std::size_t total) { calls.emplace_back(done, total); };
  TrackToFiles(dir, t.model, t.data.measurements, {}, Info(FillPolicy::kHold), nullptr, nullptr, &progress);
  const std::size_t nf = t.data.measurements.num_frames();
  ASSERT_EQ(calls.size(), nf / 7);
  for (std::size_t k = 0; k < calls.size(); ++k) {
    EXPECT_EQ(calls[k].first, 7 * (k + 1));
    EXPECT_EQ(calls[k].second, nf);
  }
}

}  // namespace
}  // namespace kinefit
