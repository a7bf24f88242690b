// The report's data assembly: a synthetic trial is tracked and written as `kinefit ik`
// writes it, then BuildReportData must give one value per frame for every series, place
// joint centres and sensors where the truth has them, and keep dropouts as nulls.
#include "kinefit/report/report.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/common/text.h"
#include "kinefit/results/outputs.h"
#include "kinefit/model/model_file.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/math/types.h"
#include "kinefit/motion/filter.h"
#include "kinefit/motion/gait_events.h"
#include "kinefit/synth/synth.h"

namespace kinefit {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Each test in its own directory: ctest runs the tests of this binary in parallel.
fs::path TestDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path dir = fs::temp_directory_path() / "kinefit_report_test" / info->name();
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

struct TrackedRun {
  Model model;
  SynthResult synth;
  TrackingResult result;
  fs::path root, data_dir, ik_dir;
};

// A sit-down trial at 25 Hz, written as `kinefit synth` and `kinefit ik` write it.
TrackedRun MakeRun(const std::string& sensors, SolverKind solver, std::vector<Dropout> dropouts = {},
                   const std::string& motion = "sit-down") {
  TrackedRun r;
  r.root = TestDir();
  r.model = LoadModel("lower-limb", sensors);
  SynthOptions o;
  o.noise_position_m = 1e-3;
  o.noise_orientation_rad = 0.005;
  o.dropouts = std::move(dropouts);
  r.synth = Synthesize(r.model, SampleBuiltinMotion(motion, r.model, 25.0), o);
  r.data_dir = r.root / "data";
  r.ik_dir = r.root / "ik";
  WriteSynthOutputs(r.data_dir, r.model, r.synth);
  TrackingOptions t;
  t.solver = solver;
  r.result = Track(r.model, r.synth.measurements, t);
  RunInfo info;
  info.model_name = r.model.name();
  info.data_path = r.data_dir.string();
  info.duration_s = r.result.time_s.back() - r.result.time_s.front();
  info.rate_hz = 25.0;
  WriteTrackingOutputs(r.ik_dir, r.model, r.result, info, nullptr);
  return r;
}

json Build(const TrackedRun& r) {
  ReportInput in;
  in.dir = r.ik_dir;
  in.model = r.model;
  return BuildReportData(in);
}

Vec3 Point(const json& flat, std::size_t f) {
  return {flat[3 * f].get<double>(), flat[3 * f + 1].get<double>(), flat[3 * f + 2].get<double>()};
}

Vec3 Vec(const json& a) { return {a[0].get<double>(), a[1].get<double>(), a[2].get<double>()}; }

// The segment's pose at frame f as the page computes it: x y z qw qx qy qz per frame, or
// for a segment on its parent joint qw qx qy qz, its origin from the parent's pose.
Pose SegmentPose(const json& d, std::size_t seg, std::size_t f) {
  const json& pose = d["motion"]["segment_poses"][seg];
  if (d["motion"]["segment_on_parent_joint"][seg].get<bool>()) {
    const json& joint = d["model"]["joints"][d["model"]["segments"][seg]["parent_joint"].get<std::size_t>()];
    const Quat q(pose[4 * f].get<double>(), pose[4 * f + 1].get<double>(), pose[4 * f + 2].get<double>(), pose[4 * f + 3].get<double>());
    const Pose parent = SegmentPose(d, joint["parent"].get<std::size_t>(), f);
    const Mat3 R = q.normalized().toRotationMatrix();
    return Pose{R, parent * Vec(joint["centre_on_parent_m"]) - R * Vec(joint["centre_on_child_m"])};
  }
  const Quat q(pose[7 * f + 3].get<double>(), pose[7 * f + 4].get<double>(), pose[7 * f + 5].get<double>(), pose[7 * f + 6].get<double>());
  return Pose{q.normalized().toRotationMatrix(), Vec3(pose[7 * f].get<double>(), pose[7 * f + 1].get<double>(), pose[7 * f + 2].get<double>())};
}

// A point given on segment `seg` in world coordinates at frame f, as the page places it.
Vec3 OnSegment(const json& d, std::size_t seg, const Vec3& p_segment, std::size_t f) { return SegmentPose(d, seg, f) * p_segment; }

TEST(ReportData, EverySeriesHasOneValuePerFrame) {
  const TrackedRun r = MakeRun("v1-markers", SolverKind::kLevenbergMarquardt);
  const json d = Build(r);
  const std::size_t nf = r.result.time_s.size();
  const std::size_t nseg = r.model.segments().size(), nj = r.model.joints().size(), ns = r.model.sensors().size();
  ASSERT_EQ(d["time_s"].size(), nf);
  EXPECT_EQ(d["model"]["segments"].size(), nseg);
  EXPECT_EQ(d["model"]["joints"].size(), nj);
  EXPECT_EQ(d["model"]["sensors"].size(), ns);

  // The run's clinical angles (its default columns), with the clinical truth beside them.
  const auto labels = AngleColumnsFor(r.model, AngleConvention::kClinical).labels;
  EXPECT_EQ(d["angles"]["labels"].get<std::vector<std::string>>(), labels);
  ASSERT_EQ(d["angles"]["values"].size(), labels.size());
  ASSERT_TRUE(d["angles"].contains("reference")) << "truth.mot beside the data is the reference";
  EXPECT_EQ(d["angles"]["reference"].size(), labels.size());
  for (std::size_t k = 0; k < labels.size(); ++k) {
    EXPECT_EQ(d["angles"]["values"][k].size(), nf) << labels[k];
    EXPECT_EQ(d["angles"]["reference"][k].size(), nf) << labels[k];
  }
  EXPECT_EQ(d["reference_path"].get<std::string>(), (r.data_dir / "truth.mot").string());

  const json& m = d["motion"];
  ASSERT_EQ(m["segment_poses"].size(), nseg);
  ASSERT_EQ(m["segment_on_parent_joint"].size(), nseg);
  int on_joint = 0;
  for (std::size_t s = 0; s < nseg; ++s) {
    const bool follows = m["segment_on_parent_joint"][s].get<bool>();
    on_joint += follows;
    EXPECT_EQ(m["segment_poses"][s].size(), (follows ? 4 : 7) * nf);
  }
  EXPECT_EQ(on_joint, static_cast<int>(nseg) - 1) << "rigid joints: every segment but the root follows its parent";
  EXPECT_FALSE(m.contains("joint_centres")) << "the page places joint centres on their segments";
  for (const auto& j : d["model"]["joints"]) EXPECT_EQ(j["centre_on_parent_m"].size(), 3);
  ASSERT_EQ(m["measured_sensors"].size(), ns);
  for (std::size_t s = 0; s < ns; ++s) {
    EXPECT_EQ(m["measured_sensors"][s].size(), 3 * nf);
    EXPECT_FALSE(d["model"]["sensors"][s].contains("orientation_on_segment")) << "position sensors have no orientation";
  }

  ASSERT_EQ(d["sensor_errors"].size(), ns);
  for (const auto& e : d["sensor_errors"]) {
    EXPECT_EQ(e["position_mm"].size(), nf);
    EXPECT_FALSE(e.contains("orientation_deg"));
    EXPECT_EQ(e["missing_frames"], 0);
    EXPECT_EQ(e["samples"], nf);
  }
  for (const char* col : {"iterations", "residual_rms_mm", "max_position_error_mm", "solve_us", "failed", "reinitialised",
                          "underdetermined", "gap_filled", "missing_sensors"}) {
    ASSERT_TRUE(d["frames"].contains(col)) << col;
    EXPECT_EQ(d["frames"][col].size(), nf) << col;
  }
  EXPECT_EQ(d["frames"]["termination"]["codes"].size(), nf);
  EXPECT_FALSE(d["frames"]["termination"]["names"].empty());
  EXPECT_FALSE(d.contains("calibration"));
  EXPECT_FALSE(d.contains("gait")) << "sitting down is no walk";
  EXPECT_TRUE(d["notes"].empty()) << d["notes"].dump();
}

TEST(ReportData, ShapesFollowTheModel) {
  const TrackedRun r = MakeRun("v1-markers", SolverKind::kLevenbergMarquardt);
  const json d = Build(r);
  for (const auto& seg : d["model"]["segments"]) {
    const std::string name = seg["name"];
    // The pelvis reaches both hips; thighs and shanks their distal joint; the feet have
    // no child joint and get one bone of their length.
    const std::size_t want = name == "Pelvis" ? 2 : 1;
    ASSERT_EQ(seg["bones"].size(), want) << name;
    if (name == "LFoot" || name == "RFoot") {
      const auto& b = seg["bones"][0];
      EXPECT_NEAR(std::hypot(b[3].get<double>(), b[4].get<double>(), b[5].get<double>()), 0.20, 1e-4) << name;
      EXPECT_GT(b[4].get<double>(), 0.0) << name << ": the foot points forward, towards its toe marker";
    }
  }
}

TEST(ReportData, JointCentresAndSensorsAreWhereTheyShouldBe) {
  const TrackedRun r = MakeRun("v1-markers", SolverKind::kLevenbergMarquardt);
  const json d = Build(r);
  const json& m = d["motion"];
  const std::size_t nf = r.result.time_s.size();
  double worst_centre = 0.0, worst_error = 0.0;
  for (std::size_t f = 0; f < nf; ++f) {
    for (std::size_t j = 0; j < r.model.joints().size(); ++j) {
      const json& joint = d["model"]["joints"][j];
      const Vec3 centre = OnSegment(d, joint["parent"].get<std::size_t>(), Vec(joint["centre_on_parent_m"]), f);
      worst_centre = std::max(worst_centre, (centre - r.synth.joint_centres_world[f][j]).norm());
    }
    for (std::size_t s = 0; s < r.model.sensors().size(); ++s) {
      // The measured point is the data's sample; its distance from the body sensor is the
      // error the run wrote.
      const Vec3 measured = Point(m["measured_sensors"][s], f);
      EXPECT_NEAR((measured - r.synth.measurements.at(f, s).p_world).norm(), 0.0, 0.9e-4) << "rounded to 0.1 mm";
      const json& sensor = d["model"]["sensors"][s];
      const Vec3 body = OnSegment(d, sensor["segment"].get<std::size_t>(), Vec(sensor["position_on_segment_m"]), f);
      const double gap_mm = (measured - body).norm() * 1e3;
      worst_error = std::max(worst_error, std::abs(gap_mm - d["sensor_errors"][s]["position_mm"][f].get<double>()));
    }
  }
  EXPECT_LT(worst_centre, 0.01) << "tracked joint centres within 1 cm of the truth (1 mm noise)";
  EXPECT_LT(worst_error, 0.4) << "mm; only rounding (0.1 mm, quaternions 1e-4, down the chain of segments) separates the drawn error vectors from sensor_errors.csv";
}

TEST(ReportData, ReferenceOverlaysTheTrackedAngles) {
  const TrackedRun r = MakeRun("v1-markers", SolverKind::kLevenbergMarquardt);
  const json d = Build(r);
  const auto& a = d["angles"];
  for (std::size_t k = 6; k < a["labels"].size(); ++k) {
    double worst = 0.0;
    for (std::size_t f = 0; f < r.result.time_s.size(); ++f) {
      worst = std::max(worst, std::abs(a["values"][k][f].get<double>() - a["reference"][k][f].get<double>()));
    }
    EXPECT_LT(worst, 10.0) << a["labels"][k] << ": the reference is on the tracked angle's branch (no 360° jumps)";
  }
}

TEST(ReportData, DropoutsAreNullAndCounted) {
  const TrackedRun r = MakeRun("v1-markers", SolverKind::kLevenbergMarquardt, {{"LThigh1", 1.0, 1.4}});
  const json d = Build(r);
  const int s = r.model.FindSensor("LThigh1");
  ASSERT_GE(s, 0);
  const json& e = d["sensor_errors"][static_cast<std::size_t>(s)];
  int expected = 0;
  for (std::size_t f = 0; f < r.result.time_s.size(); ++f) {
    const bool dropped = !r.synth.measurements.at(f, static_cast<std::size_t>(s)).valid();
    expected += dropped;
    EXPECT_EQ(e["position_mm"][f].is_null(), dropped) << "frame " << f;
    EXPECT_EQ(d["motion"]["measured_sensors"][static_cast<std::size_t>(s)][3 * f].is_null(), dropped) << "frame " << f;
    EXPECT_EQ(d["frames"]["missing_sensors"][f].get<int>(), dropped ? 1 : 0) << "frame " << f;
  }
  EXPECT_EQ(expected, 11);  // 1.0 s to 1.4 s at 25 Hz
  EXPECT_EQ(e["missing_frames"], expected);
  EXPECT_EQ(e["samples"], static_cast<int>(r.result.time_s.size()) - expected);
}

TEST(ReportData, OrientationSensorsAndThePenaltySolver) {
#ifndef KINEFIT_HAS_PENALTY
  GTEST_SKIP() << "the penalty solver is not built in";
#endif
  const TrackedRun r = MakeRun("v2-orientation", SolverKind::kPenalty);
  const json d = Build(r);
  EXPECT_EQ(d["summary"]["solver"], "penalty");
  const std::size_t nf = r.result.time_s.size();
  int with_positions = 0;
  for (std::size_t s = 0; s < r.model.sensors().size(); ++s) {
    const Sensor& sensor = r.model.sensors()[s];
    const json& e = d["sensor_errors"][s];
    EXPECT_EQ(e.contains("position_mm"), MeasuresPosition(sensor.kind)) << sensor.name;
    ASSERT_TRUE(e.contains("orientation_deg")) << sensor.name;
    EXPECT_EQ(e["orientation_deg"].size(), nf);
    EXPECT_EQ(d["motion"]["measured_sensors"][s].is_null(), !MeasuresPosition(sensor.kind)) << sensor.name;
    ASSERT_EQ(d["model"]["sensors"][s]["orientation_on_segment"].size(), 4) << sensor.name;
    EXPECT_EQ(d["motion"]["measured_sensor_quats"][s].size(), 4 * nf);
    with_positions += MeasuresPosition(sensor.kind);
  }
  EXPECT_EQ(with_positions, 1) << "v2-orientation: only the pelvis's combined sensor measures a position";
}

TEST(ReportData, CalibrationJsonIsTakenAsItIs) {
  const TrackedRun r = MakeRun("v1-markers", SolverKind::kLevenbergMarquardt);
  const json cal = {{"kinefit_calibration", 1},
                    {"joints", json::array({{{"name", "LHip"}, {"verdict", "ok"}, {"delta_max_m", 0.004}, {"singular_values", {3, 2, 1}}}})}};
  WriteFileAtomic(r.ik_dir / "calibration.json", cal.dump());
  EXPECT_EQ(Build(r)["calibration"], cal);
  WriteFileAtomic(r.ik_dir / "calibration.json", "{ not json");
  const json d = Build(r);
  EXPECT_FALSE(d.contains("calibration"));
  ASSERT_EQ(d["notes"].size(), 1u);
  EXPECT_NE(d["notes"][0].get<std::string>().find("calibration.json"), std::string::npos);
}

TEST(ReportData, RefusesAModelThatDidNotTrackTheRun) {
  const TrackedRun r = MakeRun("v1-markers", SolverKind::kLevenbergMarquardt);
  ReportInput in;
  in.dir = r.ik_dir;
  in.model = LoadModel("lower-limb", "v2-combined");
  EXPECT_THROW(BuildReportData(in), InputError);
  in.dir = r.root / "nowhere";
  EXPECT_THROW(BuildReportData(in), InputError);
}

TEST(ReportData, FindsTheModelBesideTheMeasurements) {
  const TrackedRun r = MakeRun("v1-markers", SolverKind::kLevenbergMarquardt);
  const Model m = ResolveReportModel(r.ik_dir, "", "");  // data/model.yaml, via summary.json's "data"
  EXPECT_EQ(m.sensors().size(), r.model.sensors().size());
  fs::remove(r.data_dir / "model.yaml");
  EXPECT_THROW(ResolveReportModel(r.ik_dir, "", ""), InputError);
  EXPECT_EQ(ResolveReportModel(r.ik_dir, "lower-limb", "v1-markers").sensors().size(), r.model.sensors().size());
}

// The cycles' first strikes of `side` that the detection finds on the exact kinematics.
std::vector<double> TrueStrikes(const TrackedRun& r, GaitSide side) {
  std::vector<std::vector<Pose>> X;
  KinematicsData kd(r.model);
  for (std::size_t f = 0; f < r.synth.truth.time_s.size(); ++f) {
    CalcForwardKinematics(r.model, StateFromCurves(r.model, r.synth.truth, f), kd);
    X.push_back(kd.X_world_segment);
  }
  GaitTracks tracks;
  std::string why;
  EXPECT_TRUE(GaitTracksFromModel(r.model, r.synth.truth.time_s, X, &tracks, &why)) << why;
  std::vector<double> out;
  for (const GaitCycle& c : GaitCyclesFromEvents(DetectGaitEvents(tracks), side, -1e9, 1e9)) out.push_back(c.strike_s);
  return out;
}

TEST(ReportData, GaitCyclesOfAWalkAreDetectedFromTheTrackedFeet) {
  const TrackedRun r = MakeRun("v1-markers", SolverKind::kLevenbergMarquardt, {}, "walk");
  const json d = Build(r);
  ASSERT_TRUE(d.contains("gait")) << d["notes"].dump();
  const json& g = d["gait"];
  EXPECT_EQ(g["source"], "detected");
  ASSERT_EQ(g["sides"].size(), 2u);
  const std::size_t labels = CoordinateLabels(r.model).size();
  for (const json& side : g["sides"]) {
    const GaitSide s = side["side"] == "left" ? GaitSide::kLeft : GaitSide::kRight;
    SCOPED_TRACE(side["side"].get<std::string>());
    // 6.6 s of 1.1 s strides, the left leg half a stride behind: the right one's strikes
    // at the ends are cut off (4 whole strides), the left one has 5.
    const std::vector<double> truth = TrueStrikes(r, s);
    ASSERT_EQ(side["cycles"].size(), s == GaitSide::kLeft ? 5u : 4u);
    ASSERT_EQ(side["cycles"].size(), truth.size()) << "as many as on the exact kinematics";
    for (std::size_t k = 0; k < side["cycles"].size(); ++k) {
      const json& c = side["cycles"][k];
      EXPECT_NEAR(c["start_s"].get<double>(), truth[k], 1.0 / 25.0) << "within one frame of the exact kinematics' strike";
      EXPECT_NEAR(c["stride_s"].get<double>(), 1.1, 1.0 / 25.0);
      EXPECT_GT(c["stance_pct"].get<double>(), 50.0);
      EXPECT_LT(c["stance_pct"].get<double>(), 75.0);
      // The heel lands ahead of the other foot's heel (a step, not a stride: under 0.9 m).
      EXPECT_GT(c["step_length_m"].get<double>(), 0.2);
      EXPECT_LT(c["step_length_m"].get<double>(), 0.9);
    }
    ASSERT_EQ(side["mean"].size(), labels);
    ASSERT_EQ(side["sd"].size(), labels);
    for (std::size_t k = 0; k < labels; ++k) {
      ASSERT_EQ(side["mean"][k].size(), 101u);
      ASSERT_EQ(side["sd"][k].size(), 101u);
    }
  }
  // The motion repeats exactly: every cycle's hip flexion is the same curve (SD from the
  // noise only), and the right hip's mean over its cycle follows 10° + 20° cos.
  const auto all = CoordinateLabels(r.model);
  const std::size_t hip = static_cast<std::size_t>(std::find(all.begin(), all.end(), "RHip_1") - all.begin());
  ASSERT_LT(hip, all.size());
  const json& right = g["sides"][1];
  double max_sd = 0.0, lo = 1e9, hi = -1e9;
  for (int p = 0; p < 101; ++p) {
    max_sd = std::max(max_sd, right["sd"][hip][p].get<double>());
    lo = std::min(lo, right["mean"][hip][p].get<double>());
    hi = std::max(hi, right["mean"][hip][p].get<double>());
  }
  EXPECT_LT(max_sd, 2.0);
  EXPECT_NEAR(hi, 30.0, 3.0);
  EXPECT_NEAR(lo, -10.0, 3.0);
  EXPECT_NEAR(g["cadence_steps_per_min"].get<double>(), 120.0 / 1.1, 2.0);
}

// Frames whose posture is held or extrapolated (failed, or a segment without sensors:
// frames.csv's flags) give no gait events: a walk through a small capture volume must not
// get cycles made of extrapolated feet. Here 2.0-3.4 s are flagged; the detected cycles
// lie outside it, and the ones outside are still found.
TEST(ReportData, GaitCyclesAreNotDetectedInFramesWithoutMeasuredFeet) {
  const TrackedRun r = MakeRun("v1-markers", SolverKind::kLevenbergMarquardt, {}, "walk");
  const double from = 2.0, to = 3.4;
  std::string frames = ReadFile(r.ik_dir / "frames.csv"), edited;
  std::size_t column = 0;
  bool header = true;
  for (const std::string_view line : SplitEach(frames, '\n')) {
    if (line.empty()) continue;
    std::vector<std::string> cells;
    for (const std::string_view c : SplitEach(line, ',')) cells.emplace_back(c);
    if (line.front() != '#' && header) {
      header = false;
      column = static_cast<std::size_t>(std::find(cells.begin(), cells.end(), "underdetermined") - cells.begin());
      ASSERT_LT(column, cells.size());
    } else if (line.front() != '#') {
      const double t = std::stod(cells[0]);
      if (t >= from && t <= to) cells[column] = "1";
    }
    std::string joined;
    for (std::size_t k = 0; k < cells.size(); ++k) joined += (k ? "," : "") + cells[k];
    edited += line.front() == '#' ? std::string(line) : joined;
    edited += '\n';
  }
  WriteFileAtomic(r.ik_dir / "frames.csv", edited);
  const json d = Build(r);
  ASSERT_TRUE(d.contains("gait")) << d["notes"].dump();
  std::size_t cycles = 0;
  for (const json& side : d["gait"]["sides"]) {
    for (const json& c : side["cycles"]) {
      ++cycles;
      const double start = c["start_s"].get<double>(), end = c["end_s"].get<double>();
      EXPECT_TRUE(end < from || start > to) << side["side"] << " cycle " << start << "-" << end << " overlaps the flagged "
                                            << from << "-" << to << " s";
    }
  }
  // 9 cycles on the whole walk (the test above); the flagged 1.4 s take 2-3 of each side's.
  EXPECT_GE(cycles, 3u);
  EXPECT_LT(cycles, 9u);
}

TEST(ReportData, GaitCyclesComeFromTheRecordingsEventsWhenItHasThem) {
  const TrackedRun r = MakeRun("v1-markers", SolverKind::kLevenbergMarquardt, {}, "walk");
  Measurements m = r.synth.measurements;
  m.events = {{"Right", "Foot Strike", 1.0}, {"Right", "Foot Off", 1.7}, {"Right", "Foot Strike", 2.2},
              {"Right", "Foot Off", 2.8}, {"Right", "Foot Strike", 3.2}};
  ReportInput in;
  in.dir = r.ik_dir;
  in.model = r.model;
  in.measurements = &m;
  const json d = BuildReportData(in);
  ASSERT_TRUE(d.contains("gait"));
  EXPECT_EQ(d["gait"]["source"], "events");
  const json& right = d["gait"]["sides"][1];
  ASSERT_EQ(right["cycles"].size(), 2u);
  EXPECT_NEAR(right["cycles"][0]["stance_pct"].get<double>(), 100.0 * 0.7 / 1.2, 0.005);  // rounded to 0.01 %
  EXPECT_DOUBLE_EQ(right["cycles"][1]["stride_s"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(right["stride_s"]["mean"].get<double>(), 1.1);
  EXPECT_TRUE(d["gait"]["sides"][0]["cycles"].empty());
  EXPECT_NEAR(d["gait"]["cadence_steps_per_min"].get<double>(), 120.0 / 1.1, 0.01);

  m.events = {{"Left", "Foot Strike", 100.0}};
  const json none = BuildReportData(in);
  EXPECT_EQ(none["gait"]["source"], "detected") << "events without a whole cycle: detected instead";
  EXPECT_NE(none["notes"].dump().find("no whole gait cycle"), std::string::npos);
}

TEST(ReportHtml, InlinesTheDataSafely) {
  const std::string_view page = ReportTemplate();
  ASSERT_NE(page.find("@@KINEFIT_REPORT_DATA@@"), std::string_view::npos);
  for (const char* external : {"src=\"http", "href=\"http", "url(http", "https://", "<link rel=\"stylesheet"}) {
    EXPECT_EQ(page.find(external), std::string_view::npos) << "the page may load nothing: " << external;
  }
  json d = {{"title", "a </script><script>alert(1)</script> <!-- title"}, {"x", 1}};
  const std::string html = RenderReportHtml(d);
  EXPECT_EQ(html.find("@@KINEFIT_REPORT_DATA@@"), std::string::npos);
  EXPECT_EQ(html.find("alert(1)</script>"), std::string::npos) << "'<' in the data is escaped";
  EXPECT_NE(html.find("\\u003c/script>\\u003cscript>alert(1)"), std::string::npos);
  // The page's own scripts close as many times as before.
  auto count = [](std::string_view s, std::string_view what) {
    std::size_t n = 0;
    for (auto at = s.find(what); at != std::string_view::npos; at = s.find(what, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count(html, "</script>"), count(page, "</script>"));
  // And the data read back are the data.
  const auto begin = html.find("application/json\">") + std::string("application/json\">").size();
  EXPECT_EQ(json::parse(html.substr(begin, html.find("</script>", begin) - begin)), d);
}

TEST(ReportHtml, WritesReportHtmlIntoTheRunDirectory) {
  const TrackedRun r = MakeRun("v1-markers", SolverKind::kLevenbergMarquardt);
  ReportInput in;
  in.dir = r.ik_dir;
  in.model = r.model;
  const ReportResult out = WriteReport(in);
  EXPECT_EQ(out.path, r.ik_dir / "report.html");
  ASSERT_TRUE(fs::exists(out.path));
  EXPECT_EQ(fs::file_size(out.path), out.bytes);
  EXPECT_LT(out.bytes, 3u << 20) << "a 6 s trial at 25 Hz stays far below a few MB";
  EXPECT_TRUE(out.notes.empty());
}

}  // namespace
}  // namespace kinefit

namespace kinefit {
namespace {

// The test's own reading of the packed layout (docs/report.md), independent of the page's.
std::string Gunzip(const std::string& gz) {
  z_stream z{};
  EXPECT_EQ(inflateInit2(&z, 15 + 16), Z_OK);
  std::string out;
  char buf[1 << 15];
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(gz.data()));
  z.avail_in = static_cast<uInt>(gz.size());
  int rc = Z_OK;
  while (rc == Z_OK) {
    z.next_out = reinterpret_cast<Bytef*>(buf);
    z.avail_out = sizeof buf;
    rc = inflate(&z, Z_NO_FLUSH);
    out.append(buf, sizeof buf - z.avail_out);
  }
  EXPECT_EQ(rc, Z_STREAM_END);
  inflateEnd(&z);
  return out;
}

std::string FromBase85(const std::string& s, std::size_t bytes) {
  std::string digits;
  for (char c = '!'; digits.size() < 85; ++c) {
    if (c != '"' && c != '\\' && c != '<') digits.push_back(c);
  }
  std::string out;
  for (std::size_t i = 0; i + 5 <= s.size(); i += 5) {
    uint64_t v = 0;
    for (std::size_t k = 0; k < 5; ++k) v = v * 85 + digits.find(s[i + k]);
    for (int k = 3; k >= 0; --k) out.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
  }
  EXPECT_GE(out.size(), bytes);
  out.resize(bytes);
  return out;
}

void Unpack(json& j, const std::vector<uint32_t>& codes) {
  if (j.is_object() && j.contains("$packed")) {
    const auto p = j["$packed"].get<std::vector<std::size_t>>();
    const std::size_t first = p[0], count = p[1], stride = p[2], order = p[4];
    const double scale = std::pow(10.0, static_cast<double>(p[3]));
    json out(json::value_t::array);
    for (std::size_t i = 0; i < count; ++i) out.push_back(nullptr);
    std::size_t at = first;
    for (std::size_t c = 0; c < stride; ++c) {
      double q = 0.0, delta = 0.0;
      for (std::size_t i = c; i < count; i += stride) {
        const uint32_t u = codes[at++];
        if (u == 0) continue;
        const uint64_t z = u - 1;
        const double d = (z & 1) ? -static_cast<double>((z + 1) / 2) : static_cast<double>(z / 2);
        delta = order == 2 ? delta + d : d;
        q += delta;
        out[i] = q / scale;
      }
    }
    j = std::move(out);
    return;
  }
  if (j.is_array() || j.is_object()) for (auto& v : j) Unpack(v, codes);
  if (j.is_object() && j.contains("$rows")) {
    json rows = json::array();
    for (const auto& [key, column] : j["$rows"].items()) {
      for (std::size_t i = 0; i < column.size(); ++i) {
        if (rows.size() <= i) rows.push_back(json::object());
        rows[i][key] = column[i];
      }
    }
    j = std::move(rows);
  }
}

json UnpackAll(json packed) {
  if (!packed.contains("$packed_stream")) return packed;
  const std::string planes = Gunzip(FromBase85(packed["$packed_stream"]["gzip_base85"].get<std::string>(), packed["$packed_stream"]["gzip_bytes"].get<std::size_t>()));
  const std::size_t n = packed["$packed_stream"]["values"].get<std::size_t>();
  EXPECT_EQ(planes.size(), 4 * n);
  std::vector<uint32_t> codes(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t b = 0; b < 4; ++b) codes[i] |= static_cast<uint32_t>(static_cast<uint8_t>(planes[b * n + i])) << (8 * b);
  }
  packed.erase("$packed_stream");
  Unpack(packed, codes);
  return packed;
}

TEST(ReportHtml, PackingGivesBackEveryValueExactly) {
  const TrackedRun r = MakeRun("v1-markers", SolverKind::kLevenbergMarquardt, {{"LThigh1", 1.0, 1.4}});
  const json d = Build(r);
  const json packed = PackReportData(d);
  ASSERT_TRUE(packed.contains("$packed_stream"));
  EXPECT_TRUE(packed["motion"]["segment_poses"][0].contains("$packed")) << "the long arrays are packed";
  int second_order = 0;
  for (const auto& a : packed["angles"]["reference"]) second_order += a["$packed"][4] == 2;
  EXPECT_GT(second_order, 0) << "smooth curves (the exact reference): second differences";
  EXPECT_EQ(packed["frames"]["failed"]["$packed"][4], 1) << "flags: first differences";
  EXPECT_EQ(packed["motion"]["bounds_m"], d["motion"]["bounds_m"]) << "short arrays stay as they are";
  EXPECT_EQ(UnpackAll(packed), d) << "lossless: the same numbers, nulls where they were";
  EXPECT_LT(packed.dump().size() * 3, d.dump().size()) << "and at least 3 times smaller (a short trial; 10 minutes: ~8 times)";
}

TEST(ReportHtml, PackingKeepsWhatItCannotRepresent) {
  // Values with more than 9 decimals, huge jumps, mixed with text: left as they are.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  json irrational = json::array(), jumps = json::array(), mixed = json::array(), ints = json::array(), rows = json::array();
  for (int k = 0; k < 64; ++k) {
    rows.push_back({{"start_s", 0.25 * k}, {"foot_off_s", k == 3 ? json(nullptr) : json(0.25 * k + 0.5)}});
    irrational.push_back(u(rng));
    jumps.push_back(k % 2 ? 4e9 : -4e9);
    mixed.push_back(k == 10 ? json("x") : json(k));
    ints.push_back(k == 5 ? json(nullptr) : json(k * k - 300));
  }
  const json d = {{"time_s", ints}, {"a", irrational}, {"b", jumps}, {"c", mixed}, {"d", {{"e", ints}}}, {"rows", rows}};
  const json packed = PackReportData(d);
  EXPECT_EQ(packed["a"], irrational);
  EXPECT_EQ(packed["b"], jumps);
  EXPECT_EQ(packed["c"], mixed);
  EXPECT_TRUE(packed["d"]["e"].contains("$packed"));
  EXPECT_TRUE(packed["rows"]["$rows"]["start_s"].contains("$packed")) << "rows of numbers: by columns, packed";
  EXPECT_EQ(UnpackAll(packed), d);
}

}  // namespace
}  // namespace kinefit

namespace kinefit {
namespace {

TEST(ReportData, NormalBandIsResampledOverTheCycle) {
  const TrackedRun r = MakeRun("v1-markers", SolverKind::kLevenbergMarquardt, {}, "walk");
  const fs::path normal = r.root / "normal.csv";
  {
    std::ofstream f(normal);
    f << "# a made-up band: knee mean = 2 * percent, sd = 5\npercent,knee_angle_mean,knee_angle_sd\n";
    for (int p = 0; p <= 100; p += 5) f << p << "," << 2 * p << ",5\n";
  }
  ReportInput in;
  in.dir = r.ik_dir;
  in.model = r.model;
  in.normal = normal;
  const json d = BuildReportData(in);
  ASSERT_TRUE(d.contains("normal"));
  const json& knee = d["normal"]["curves"]["knee_angle"];
  ASSERT_EQ(knee["mean"].size(), 101);
  for (int p = 0; p <= 100; ++p) {
    EXPECT_NEAR(knee["mean"][static_cast<std::size_t>(p)].get<double>(), 2.0 * p, 1e-9) << p << " % (between the file's rows too)";
    EXPECT_NEAR(knee["sd"][static_cast<std::size_t>(p)].get<double>(), 5.0, 1e-9);
  }
  // Bad files: a percent out of order, a mean without its SD.
  {
    std::ofstream f(normal);
    f << "percent,knee_angle_mean,knee_angle_sd\n0,1,1\n50,1,1\n40,1,1\n";
  }
  try {
    BuildReportData(in);
    FAIL() << "a decreasing percent was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(":4"), std::string::npos) << e.what();
  }
  {
    std::ofstream f(normal);
    f << "percent,knee_angle_mean\n0,1\n100,1\n";
  }
  EXPECT_THROW(BuildReportData(in), InputError);
}

}  // namespace
}  // namespace kinefit

namespace kinefit {
namespace {

// A long trial's 3D motion is stored every step-th frame (here a short one with a small
// max_motion_frames); its plots keep every frame, and the packed page gives both back.
TEST(ReportData, LongTrialsDecimateOnlyThe3dMotion) {
  const TrackedRun r = MakeRun("v1-markers", SolverKind::kLevenbergMarquardt, {{"LThigh1", 1.0, 1.4}});
  ReportInput in;
  in.dir = r.ik_dir;
  in.model = r.model;
  in.max_motion_frames = 40;
  const json d = BuildReportData(in);
  const std::size_t nf = r.result.time_s.size(), step = (nf + 39) / 40, n3 = (nf + step - 1) / step;
  ASSERT_GT(nf, 80u);
  ASSERT_EQ(d["motion"]["frame_step"].get<std::size_t>(), step);
  ASSERT_EQ(d["time_s"].size(), nf);
  for (const json& a : d["angles"]["values"]) EXPECT_EQ(a.size(), nf);
  for (const json& e : d["sensor_errors"]) EXPECT_EQ(e["position_mm"].size(), nf);
  const int s = r.model.FindSensor("LThigh1");
  const json& measured = d["motion"]["measured_sensors"][static_cast<std::size_t>(s)];
  ASSERT_EQ(measured.size(), 3 * n3);
  for (std::size_t k = 0; k < n3; ++k) {
    const Sample& x = r.synth.measurements.at(k * step, static_cast<std::size_t>(s));
    ASSERT_EQ(measured[3 * k].is_null(), !x.valid()) << "3D frame " << k;
    if (x.valid()) EXPECT_LT((Point(measured, k) - x.p_world).norm(), 1e-4) << "3D frame " << k << " is data frame " << k * step;
  }
  for (std::size_t seg = 0; seg < r.model.segments().size(); ++seg) {
    const std::size_t per = d["motion"]["segment_on_parent_joint"][seg].get<bool>() ? 4 : 7;
    ASSERT_EQ(d["motion"]["segment_poses"][seg].size(), per * n3) << r.model.segments()[seg].name;
  }
  // A joint centre at 3D frame k is where the tracked pose of frame k * step puts it.
  const Joint& knee = r.model.joints()[static_cast<std::size_t>(r.model.FindJoint("LKnee"))];
  for (std::size_t k = 0; k < n3; k += 7) {
    const Vec3 page = OnSegment(d, static_cast<std::size_t>(knee.parent), knee.X_parent_jointP.p, k);
    const Vec3 run = r.result.X_world_segment[k * step][static_cast<std::size_t>(knee.parent)] * knee.X_parent_jointP.p;
    EXPECT_LT((page - run).norm(), 1e-4) << "3D frame " << k;
  }
  EXPECT_EQ(UnpackAll(PackReportData(d)), d);
}

TEST(ReportData, TimeRangeKeepsOnlyItsFrames) {
  const TrackedRun r = MakeRun("v1-markers", SolverKind::kLevenbergMarquardt);
  const json all = Build(r);
  ReportInput in;
  in.dir = r.ik_dir;
  in.model = r.model;
  in.time_range_s = {1.0, 2.5};
  const json d = BuildReportData(in);
  std::size_t first = 0, count = 0;
  for (std::size_t f = 0; f < r.result.time_s.size(); ++f) {
    const double t = r.result.time_s[f];
    if (t < 1.0 - 1e-9 || t > 2.5 + 1e-9) continue;
    if (count++ == 0) first = f;
  }
  ASSERT_EQ(count, 38u);  // 1.0 to 2.5 s at 25 Hz
  ASSERT_EQ(d["time_s"].size(), count);
  EXPECT_NEAR(d["time_s"][0].get<double>(), 1.0, 1e-6);
  EXPECT_NEAR(d["time_s"][count - 1].get<double>(), r.result.time_s[first + count - 1], 1e-6);
  EXPECT_GT(r.result.time_s[first + count], 2.5);
  for (std::size_t k = 0; k < d["angles"]["values"].size(); ++k) {
    for (std::size_t f = 0; f < count; ++f) {
      ASSERT_EQ(d["angles"]["values"][k][f], all["angles"]["values"][k][first + f]) << "angle " << k << ", frame " << f;
      ASSERT_EQ(d["angles"]["reference"][k][f], all["angles"]["reference"][k][first + f]);
    }
  }
  for (std::size_t s = 0; s < d["sensor_errors"].size(); ++s) {
    ASSERT_EQ(d["sensor_errors"][s]["position_mm"][count - 1], all["sensor_errors"][s]["position_mm"][first + count - 1]);
  }
  EXPECT_EQ(d["frames"]["iterations"][0], all["frames"]["iterations"][first]);
  EXPECT_EQ(Point(d["motion"]["measured_sensors"][0], 0), Point(all["motion"]["measured_sensors"][0], first));
  EXPECT_TRUE(std::any_of(d["notes"].begin(), d["notes"].end(), [](const json& n) { return n.get<std::string>().find("--time-range") != std::string::npos; }));
  in.time_range_s = {20.0, 30.0};
  EXPECT_THROW(BuildReportData(in), InputError) << "no frame in the range";
  in.time_range_s = {2.0, 1.0};
  EXPECT_THROW(BuildReportData(in), InputError) << "start after end";
}

// `kinefit report DIR` when the data file is gone: the report it could write lacks the
// measured sensors, so the existing one is kept unless the caller forces it.
TEST(ReportHtml, KeepsABetterReport) {
  const TrackedRun r = MakeRun("v1-markers", SolverKind::kLevenbergMarquardt);
  ReportInput in;
  in.dir = r.ik_dir;
  in.model = r.model;
  in.keep_better_report = true;
  const ReportResult first = WriteReport(in);
  const std::string before = ReadFile(first.path);
  EXPECT_NO_THROW(WriteReport(in)) << "the same report again replaces itself";
  fs::remove_all(r.data_dir);
  try {
    WriteReport(in);
    ADD_FAILURE() << "a report without the measured sensors replaced one with them";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("measured sensors"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--force"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ReadFile(first.path), before) << "the existing report is kept as it was";
  in.keep_better_report = false;
  const ReportResult forced = WriteReport(in);
  EXPECT_NE(ReadFile(forced.path), before);
  const auto has = [](const json& d, const std::string& part) {
    const auto parts = ReportParts(d);
    return std::find(parts.begin(), parts.end(), part) != parts.end();
  };
  const json now = BuildReportData(in);
  EXPECT_FALSE(has(now, "measured sensors"));
  EXPECT_FALSE(has(now, "a reference motion")) << "truth.mot was beside the data";
}

// A run tracked with --lowpass (summary.json's provenance): the report shows the filtered
// markers the run fitted, the raw ones from the file, and how far the filter moved them.
TEST(ReportData, LowpassRunsShowRawAndFilteredMarkers) {
  const TrackedRun r = MakeRun("v1-markers", SolverKind::kLevenbergMarquardt, {{"LThigh1", 1.0, 1.4}});
  json summary = json::parse(ReadFile(r.ik_dir / "summary.json"));
  summary["provenance"]["options"]["lowpass_hz"] = 4.0;
  WriteFileAtomic(r.ik_dir / "summary.json", summary.dump(1));
  const json d = Build(r);
  Measurements filtered = r.synth.measurements;
  LowpassMarkers(filtered, 4.0);
  EXPECT_EQ(d["lowpass_hz"], 4.0);
  const std::size_t nf = r.result.time_s.size();
  double largest_shift_mm = 0.0;
  for (const char* name : {"LThigh1", "RLowerLeg1"}) {
    ASSERT_GE(r.model.FindSensor(name), 0) << name;
    const auto s = static_cast<std::size_t>(r.model.FindSensor(name));
    const json& m = d["motion"]["measured_sensors"][s];
    const json& raw = d["motion"]["raw_measured_sensors"][s];
    const json& shift = d["sensor_errors"][s]["lowpass_shift_mm"];
    ASSERT_EQ(raw.size(), 3 * nf);
    ASSERT_EQ(shift.size(), nf);
    for (std::size_t f = 0; f < nf; ++f) {
      const Sample& x = r.synth.measurements.at(f, s);
      ASSERT_EQ(raw[3 * f].is_null(), !x.valid());
      ASSERT_EQ(shift[f].is_null(), !x.valid());
      if (!x.valid()) continue;
      EXPECT_LT((Point(raw, f) - x.p_world).norm(), 1e-4) << name << " frame " << f;
      EXPECT_LT((Point(m, f) - filtered.at(f, s).p_world).norm(), 1e-4) << name << " frame " << f;
      EXPECT_NEAR(shift[f].get<double>(), 1e3 * (filtered.at(f, s).p_world - x.p_world).norm(), 0.06) << name << " frame " << f;
      largest_shift_mm = std::max(largest_shift_mm, shift[f].get<double>());
    }
  }
  EXPECT_GT(largest_shift_mm, 0.5) << "4 Hz takes off most of the 1 mm noise";
  const auto parts = ReportParts(d);
  EXPECT_NE(std::find(parts.begin(), parts.end(), "raw (unfiltered) markers"), parts.end());
}

}  // namespace
}  // namespace kinefit

namespace kinefit {
namespace {

// The contract with a caller that streams its measurements (ReportInput::measurements
// null): the report reads ReportInput::data itself, even when summary.json names none.
TEST(ReportData, ReadsTheMeasurementsItselfWithoutTheCallers) {
  const TrackedRun r = MakeRun("v1-markers", SolverKind::kLevenbergMarquardt, {{"LThigh1", 1.0, 1.4}});
  json summary = json::parse(ReadFile(r.ik_dir / "summary.json"));
  summary.erase("data");
  WriteFileAtomic(r.ik_dir / "summary.json", summary.dump(1));
  ReportInput in;
  in.dir = r.ik_dir;
  in.model = r.model;
  in.data = r.data_dir;
  ASSERT_EQ(in.measurements, nullptr);
  const json d = BuildReportData(in);
  EXPECT_EQ(d["data_path"], r.data_dir.string());
  for (std::size_t s = 0; s < r.model.sensors().size(); ++s) {
    const json& m = d["motion"]["measured_sensors"][s];
    ASSERT_EQ(m.size(), 3 * r.result.time_s.size()) << r.model.sensors()[s].name;
    for (std::size_t f = 0; f < r.result.time_s.size(); f += 5) {
      const Sample& x = r.synth.measurements.at(f, s);
      ASSERT_EQ(m[3 * f].is_null(), !x.valid());
      if (x.valid()) EXPECT_LT((Point(m, f) - x.p_world).norm(), 1e-4) << r.model.sensors()[s].name << " frame " << f;
    }
  }
  EXPECT_TRUE(d["angles"].contains("reference")) << "truth.mot beside the given data";
}

}  // namespace
}  // namespace kinefit
