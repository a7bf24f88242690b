// The streamed outputs (results/sinks.h): TrackToFiles writes, frame by frame, the same
// bytes as tracking the whole trial and writing its result, apart from the solve times.
#include "kinefit/results/sinks.h"

#include <gtest/gtest.h>

#include <sstream>

#include "kinefit/common/files.h"
#include "kinefit/common/text.h"
#include "kinefit/ik/trial_stream.h"
#include "kinefit/io/trc.h"
#include "kinefit/io/c3d.h"
#include "kinefit/motion/filter.h"
#include "kinefit/motion/sensor_map.h"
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

// The runs in dir/streamed and dir/whole wrote the same files (but for wall times).
void ExpectSameOutputs(const std::filesystem::path& dir, const StreamedRun& streamed, const StreamedRun& whole) {
  EXPECT_EQ(streamed.summary.warnings, whole.summary.warnings);
  EXPECT_EQ(streamed.summary.stats.frames, whole.summary.stats.frames);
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

// `kinefit ik` on a TRC or C3D reads it in blocks (ik/trial_stream.h): the outputs are
// those of the whole trial read at once, with gaps filled across block boundaries, a gap
// too long to fill, a sensor without data and the checks' frames picked from passes over
// the file.
void ExpectBlocksTrackAsTheWholeTrial(const std::string& extension) {
  SCOPED_TRACE(extension);
  Trial t;
  const std::string unfilled = t.model.sensors()[3].name, empty = t.model.sensors()[7].name;
  for (std::size_t f = 0; f < t.data.measurements.num_frames(); ++f) {
    const double time = t.data.measurements.time_s[f];
    if (time >= 1.0 && time <= 1.6) t.data.measurements.at(f, 3).quality = 0.0;  // 0.6 s: not filled
    t.data.measurements.at(f, 7).quality = 0.0;
  }
  const std::filesystem::path dir = testing::ScratchDir() / extension, trc = dir / ("trial." + extension);
  std::filesystem::create_directories(dir);
  if (extension == "trc") io::WriteTrc(trc, MarkerTableFromMeasurements(t.data.measurements), "mm");
  if (extension == "c3d") io::WriteC3d(trc, C3dFromMeasurements(t.data.measurements));
  TrackingOptions o;
  o.max_gap_fill_s = 0.25;  // fills RLowerLeg2's 0.2 s dropout (10 frames at 50 Hz) across blocks of 7
  o.allow_underdetermined = true;
  std::vector<std::string> notes;
  const Measurements whole_data = LoadMeasurements(trc, &notes);
  const StreamedRun whole = TrackToFiles(dir / "whole", t.model, whole_data, o, Info(), &t.truth);
  const std::unique_ptr<FrameBlocks> blocks = OpenLabFileBlocks(trc, 7);
  ASSERT_NE(blocks, nullptr);
  const ScannedTrial scan = ScanTrial(t.model, *blocks, o);
  EXPECT_EQ(blocks->Warnings(), notes);
  EXPECT_EQ(scan.frames, whole_data.num_frames());
  ASSERT_EQ(scan.warnings.size(), 1u);
  EXPECT_NE(scan.warnings[0].find(empty), std::string::npos);
  const StreamedRun streamed = TrackToFiles(dir / "streamed", t.model, *blocks, scan, o, Info(), &t.truth);

  int filled = 0;
  const std::string frames_csv = ReadFile(dir / "whole" / "frames.csv");
  for (const std::string_view line : SplitEach(frames_csv, '\n')) {
    const std::vector<std::string_view> cells = SplitEach(line, ',');
    filled += cells.size() == 17 && cells[14] == "1";  // gap_filled
  }
  EXPECT_GT(filled, 5) << "the 0.2 s dropout is filled";
  ExpectSameOutputs(dir, streamed, whole);
}

TEST(TrackingSink, ATrcTrackedInBlocksGivesTheOutputsOfTheWholeTrial) { ExpectBlocksTrackAsTheWholeTrial("trc"); }
TEST(TrackingSink, AC3dTrackedInBlocksGivesTheOutputsOfTheWholeTrial) { ExpectBlocksTrackAsTheWholeTrial("c3d"); }

// `kinefit ik --map M --time-range T0 T1` reads in blocks too: each block through the map
// (lab labels renamed to the model's sensors, a label the map leaves out) and only the
// frames of the range, with the outputs of the whole trial mapped and cropped.
TEST(TrackingSink, AMappedAndCroppedC3dTrackedInBlocksGivesTheOutputsOfTheWholeTrial) {
  Trial t;
  Measurements lab = t.data.measurements;
  std::string yaml = "kinefit_sensor_map: 1\nname: lab\nsensors:\n";
  for (std::size_t s = 0; s < lab.num_sensors(); ++s) {
    const Sensor& sensor = t.model.sensors()[static_cast<std::size_t>(t.model.FindSensor(lab.sensor_names[s]))];
    yaml += "  - {marker: lab_" + sensor.name + ", name: " + sensor.name + ", segment: " +
            t.model.segments()[static_cast<std::size_t>(sensor.segment)].name + "}\n";
    lab.sensor_names[s] = "lab_" + lab.sensor_names[s];
  }
  // The samples are re-laid out from the unchanged trial: `lab`'s stride grows with the name.
  const Measurements& original = t.data.measurements;
  lab.sensor_names.push_back("unmapped");  // a copy of the first marker, left out by the map
  lab.kinds.push_back(SensorKind::kPosition);
  std::vector<Sample> samples;
  for (std::size_t f = 0; f < original.num_frames(); ++f) {
    for (std::size_t s = 0; s < original.num_sensors(); ++s) samples.push_back(original.at(f, s));
    samples.push_back(original.at(f, 0));
  }
  lab.samples = samples;
  const std::filesystem::path dir = testing::ScratchDir(), c3d = dir / "trial.c3d", map_file = dir / "lab.yaml";
  io::WriteC3d(c3d, C3dFromMeasurements(lab));
  WriteFileAtomic(map_file, yaml);
  const SensorMap map = LoadSensorMap(map_file.string());
  ASSERT_TRUE(MapAppliesPerBlock(map, t.model));
  TrackingOptions o;
  o.max_gap_fill_s = 0.25;
  const double t0 = 0.5, t1 = 1.7;

  std::vector<std::string> notes;
  const Measurements whole_data = CropToTimeRange(ApplySensorMap(map, LoadMeasurements(c3d, &notes), nullptr, &notes), t0, t1);
  const StreamedRun whole = TrackToFiles(dir / "whole", t.model, whole_data, o, Info(), &t.truth);
  std::vector<std::string> map_notes;
  std::unique_ptr<FrameBlocks> blocks = CropBlocks(MapBlocks(OpenLabFileBlocks(c3d, 7), map), t0, t1);
  ApplySensorMap(map, OpenLabFileBlocks(c3d)->sensors(), nullptr, &map_notes);  // the label notes
  const ScannedTrial scan = ScanTrial(t.model, *blocks, o);
  EXPECT_EQ(scan.frames, whole_data.num_frames());
  EXPECT_EQ(scan.first_time_s, whole_data.time_s.front());
  EXPECT_LT(scan.frames, lab.num_frames()) << "the range crops";
  std::vector<std::string> block_notes = blocks->Warnings();
  block_notes.insert(block_notes.end(), map_notes.begin(), map_notes.end());
  EXPECT_EQ(block_notes, notes);
  EXPECT_NE(::testing::PrintToString(notes).find("unmapped"), std::string::npos) << ::testing::PrintToString(notes);
  const StreamedRun streamed = TrackToFiles(dir / "streamed", t.model, *blocks, scan, o, Info(), &t.truth);
  ExpectSameOutputs(dir, streamed, whole);

  // The range's errors are CropToTimeRange's.
  const Measurements all = LoadMeasurements(c3d);
  for (const auto& [a, b] : {std::pair{1e3, 2e3}, std::pair{1.0, 0.5}}) {
    std::string expected, got;
    try {
      CropToTimeRange(all, a, b);
    } catch (const InputError& e) {
      expected = e.what();
    }
    try {
      std::unique_ptr<FrameBlocks> cropped = CropBlocks(OpenLabFileBlocks(c3d, 7), a, b);
      Measurements block;
      while (cropped->Next(block)) {}
    } catch (const InputError& e) {
      got = e.what();
    }
    EXPECT_FALSE(expected.empty());
    EXPECT_EQ(got, expected);
  }
}

}  // namespace
}  // namespace kinefit
