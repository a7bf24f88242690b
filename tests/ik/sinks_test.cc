// The streamed outputs (results/sinks.h): TrackToFiles writes, frame by frame, the same
// bytes as tracking the whole trial and writing its result, apart from the solve times.
#include "kinefit/results/sinks.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <sstream>

#include "kinefit/common/files.h"
#include "kinefit/common/text.h"
#include "kinefit/ik/trial_stream.h"
#include "kinefit/io/trc.h"
#include "kinefit/motion/lab_files.h"
#include "kinefit/motion/measurement_blocks.h"
#include "kinefit/io/sto.h"
#include "kinefit/model/model_file.h"
#include "kinefit/synth/synth.h"
#include "test_util.h"

namespace kinefit {
namespace {

// frames.csv without its solve_us column (wall time), line by line.
std::string WithoutSolveTime(const std::string& csv) {
  std::istringstream in(csv);
  std::string line, out;
  while (std::getline(in, line)) {
    if (line.starts_with("# kinefit run ")) {  // the provenance line
      out += line + "\n";
      continue;
    }
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    EXPECT_EQ(cells.size(), 17u) << line;
    if (cells.size() > 8) cells.erase(cells.begin() + 8);
    for (const auto& c : cells) out += c + ",";
    out += "\n";
  }
  return out;
}

nlohmann::json WithoutTimes(nlohmann::json j) {
  for (const char* key : {"compute_s", "time_factor", "solve_us_mean", "solve_us_median"}) {
    EXPECT_TRUE(j.contains(key)) << key;
    j.erase(key);
  }
  return j;
}

struct Trial {
  Model model = LoadModel("lower-limb", "v1-markers");
  SynthResult data;
  io::NumericTable truth;
  Trial() {
    SynthOptions so;
    so.noise_position_m = 1e-3;
    so.dropouts.push_back({"RLowerLeg2", 0.3, 0.5});
    data = Synthesize(model, SampleBuiltinMotion("sit-down", model, 50.0), so);
    truth = ToMotTable(data.truth, "truth");
  }
};

RunInfo Info() {
  RunInfo info;
  info.run_id = "test-run";
  info.model_name = "lower-limb";
  info.data_path = "synth";
  info.provenance = {{"version", "test"}, {"options", {{"solver", "lm"}}}};
  return info;
}

TEST(TrackingSink, StreamedOutputsAreByteIdenticalToTheWholeResult) {
  const Trial t;
  const std::filesystem::path dir = testing::ScratchDir(), streamed = dir / "streamed", whole = dir / "whole";
  std::filesystem::create_directories(streamed);
  TrackingOptions o;
  o.max_gap_fill_s = 0.1;  // gap filling and its flags go through the same path
  const StreamedRun run = TrackToFiles(streamed, t.model, t.data.measurements, o, Info(), &t.truth);

  const TrackingResult r = Track(t.model, t.data.measurements, o);
  RunInfo info = Info();
  info.duration_s = r.time_s.back() - r.time_s.front();
  info.rate_hz = static_cast<double>(r.time_s.size() - 1) / info.duration_s;
  const AngleErrors truth = CompareAngles(t.model, r, t.truth);
  WriteTrackingOutputs(whole, t.model, r, info, &truth);

  ASSERT_TRUE(run.truth);
  EXPECT_EQ(run.truth->labels, truth.labels);
  EXPECT_EQ(run.truth->max_deg, truth.max_deg);
  EXPECT_EQ(run.truth->rms_deg, truth.rms_deg);
  EXPECT_EQ(run.info.duration_s, info.duration_s);
  EXPECT_EQ(run.info.rate_hz, info.rate_hz);
  EXPECT_FALSE(run.summary.interrupted);
  for (const char* name : {"joint_angles.mot", "joint_angles.csv", "segment_poses.csv", "sensor_errors.csv"}) {
    const std::string a = ReadFile(streamed / name), b = ReadFile(whole / name);
    EXPECT_GT(a.size(), 1000u) << name;
    EXPECT_TRUE(a == b) << name << " differs";
  }
  EXPECT_EQ(WithoutSolveTime(ReadFile(streamed / "frames.csv")), WithoutSolveTime(ReadFile(whole / "frames.csv")));
  EXPECT_EQ(WithoutTimes(nlohmann::json::parse(ReadFile(streamed / "summary.json"))),
            WithoutTimes(nlohmann::json::parse(ReadFile(whole / "summary.json"))));
  // No temporary file is left beside the outputs.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(streamed)) {
    EXPECT_NE(e.path().filename().string()[0], '.') << e.path();
    ++files;
  }
  EXPECT_EQ(files, 6);
}

TEST(TrackingSink, MotReadsBackAsTheAnglesOfTheResult) {
  const Trial t;
  const std::filesystem::path dir = testing::ScratchDir();
  const TrackingResult r = Track(t.model, t.data.measurements, {});
  WriteTrackingOutputs(dir, t.model, r, Info(), nullptr);
  const io::NumericTable mot = io::ReadSto(dir / "joint_angles.mot");
  const io::NumericTable expected = AngleTable(t.model, r, AngleConvention::kClinical);
  ASSERT_EQ(mot.time_s.size(), r.time_s.size());
  ASSERT_EQ(mot.labels, expected.labels);
  EXPECT_EQ(*mot.HeaderValue("kinefit_run"), "test-run");
  // 12 significant digits.
  EXPECT_LT((mot.values - expected.values).cwiseAbs().maxCoeff(), 1e-9 * std::max(1.0, expected.values.cwiseAbs().maxCoeff()));
}

TEST(TrackingSink, AnUnfinishedSinkLeavesNoFile) {
  const Trial t;
  const std::filesystem::path dir = testing::ScratchDir();
  {
    TrackingSink sink(dir, t.model, Info());
    const TrackingResult r = Track(t.model, t.data.measurements, {});
    std::vector<double> e(t.model.sensors().size(), 0.001);
    for (std::size_t f = 0; f < r.frames.size(); ++f) sink.Add(r.frames[f], r.states[f], r.X_world_segment[f], e, e);
  }  // destroyed without Finish(): an interrupted write
  EXPECT_TRUE(std::filesystem::is_empty(dir));
}

TEST(TrackingSink, AStopFlagEndsTheRunWithAFlaggedCompleteResult) {
  const Trial t;
  const std::filesystem::path dir = testing::ScratchDir();
  volatile std::sig_atomic_t stop = SIGINT;  // already raised: no frame is tracked
  const StreamedRun run = TrackToFiles(dir, t.model, t.data.measurements, {}, Info(), nullptr, &stop);
  EXPECT_TRUE(run.summary.interrupted);
  EXPECT_EQ(run.summary.stats.frames, 0u);
  const nlohmann::json j = nlohmann::json::parse(ReadFile(dir / "summary.json"));
  EXPECT_EQ(j["interrupted"], true);
  EXPECT_EQ(j["frames"], 0);
  EXPECT_NE(j["warnings"].dump().find("interrupted by a signal after 0 of"), std::string::npos) << j["warnings"].dump();
  EXPECT_NE(ReadFile(dir / "joint_angles.mot").find("\nnRows=0\n"), std::string::npos);
}

// `kinefit ik` on a TRC reads it in blocks (ik/trial_stream.h): the outputs are those of
// the whole trial read at once, with gaps filled across block boundaries, a gap too long
// to fill, a sensor without data and the checks' frames picked from passes over the file.
TEST(TrackingSink, ATrcTrackedInBlocksGivesTheOutputsOfTheWholeTrial) {
  Trial t;
  const std::string unfilled = t.model.sensors()[3].name, empty = t.model.sensors()[7].name;
  for (std::size_t f = 0; f < t.data.measurements.num_frames(); ++f) {
    const double time = t.data.measurements.time_s[f];
    if (time >= 1.0 && time <= 1.6) t.data.measurements.at(f, 3).quality = 0.0;  // 0.6 s: not filled
    t.data.measurements.at(f, 7).quality = 0.0;
  }
  const std::filesystem::path dir = testing::ScratchDir(), trc = dir / "trial.trc";
  io::WriteTrc(trc, MarkerTableFromMeasurements(t.data.measurements), "mm");
  TrackingOptions o;
  o.max_gap_fill_s = 0.25;  // fills RLowerLeg2's 0.2 s dropout (10 frames at 50 Hz) across blocks of 7
  o.allow_underdetermined = true;
  std::vector<std::string> notes;
  const Measurements whole_data = LoadMeasurements(trc, &notes);
  const StreamedRun whole = TrackToFiles(dir / "whole", t.model, whole_data, o, Info(), &t.truth);
  const std::unique_ptr<FrameBlocks> blocks = OpenTrcBlocks(trc, 7);
  const ScannedTrial scan = ScanTrial(t.model, *blocks, o);
  EXPECT_EQ(blocks->Warnings(), notes);
  EXPECT_EQ(scan.frames, whole_data.num_frames());
  ASSERT_EQ(scan.warnings.size(), 1u);
  EXPECT_NE(scan.warnings[0].find(empty), std::string::npos);
  const StreamedRun streamed = TrackToFiles(dir / "streamed", t.model, *blocks, scan, o, Info(), &t.truth);

  int filled = 0;
  const std::string frames_csv = ReadFile(dir / "whole" / "frames.csv");
  std::vector<std::string_view> header;
  std::size_t gap_filled = 0;
  for (const std::string_view line : SplitEach(frames_csv, '\n')) {
    if (line.empty() || line.front() == '#') continue;  // the provenance line
    const std::vector<std::string_view> cells = SplitEach(line, ',');
    if (header.empty()) {
      header = cells;
      gap_filled = static_cast<std::size_t>(std::find(header.begin(), header.end(), "gap_filled") - header.begin());
      ASSERT_LT(gap_filled, header.size()) << "frames.csv has a gap_filled column";
      continue;
    }
    filled += cells.size() == header.size() && cells[gap_filled] == "1";
  }
  EXPECT_GT(filled, 5) << "the 0.2 s dropout is filled";
  EXPECT_EQ(streamed.summary.warnings, whole.summary.warnings);
  EXPECT_EQ(streamed.info.duration_s, whole.info.duration_s);
  ASSERT_TRUE(streamed.truth && whole.truth);
  EXPECT_EQ(streamed.truth->rms_deg, whole.truth->rms_deg);
  for (const char* name : {"joint_angles.mot", "joint_angles.csv", "segment_poses.csv", "sensor_errors.csv"}) {
    const std::string a = ReadFile(dir / "streamed" / name), b = ReadFile(dir / "whole" / name);
    EXPECT_GT(a.size(), 1000u) << name;
    EXPECT_TRUE(a == b) << name << " differs";
  }
  EXPECT_EQ(WithoutSolveTime(ReadFile(dir / "streamed" / "frames.csv")), WithoutSolveTime(ReadFile(dir / "whole" / "frames.csv")));
  EXPECT_EQ(WithoutTimes(nlohmann::json::parse(ReadFile(dir / "streamed" / "summary.json"))),
            WithoutTimes(nlohmann::json::parse(ReadFile(dir / "whole" / "summary.json"))));
}

}  // namespace
}  // namespace kinefit
