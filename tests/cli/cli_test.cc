// The CLI as a user runs it: exit codes, messages on stderr, files written.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "kinefit/common/files.h"
#include "kinefit/io/sto.h"
#include "run_kinefit.h"

namespace {

using ::testing::HasSubstr;

using Result = kinefit::testing::RunResult;
using kinefit::testing::RunKinefit;

std::filesystem::path Temp(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("kinefit_cli_" + name);
  std::filesystem::remove_all(d);
  return d;
}

TEST(Cli, ModelShowLowerLimb) {
  const Result r = RunKinefit("model show lower-limb --sensors v1-markers");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("7 segments, 6 joints (6 ball), 24 DOF, 15 sensors"));
  EXPECT_THAT(r.output, HasSubstr("every segment is observable"));
}

TEST(Cli, ModelShowFullBodyIsJustAFile) {
  const Result r = RunKinefit("model show full-body");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("15 segments, 14 joints (14 ball), 48 DOF"));
}

TEST(Cli, ModelShowBadFileNamesTheLine) {
  const auto dir = Temp("badmodel");
  kinefit::WriteFileAtomic(dir / "m.yaml", "kinefit_model: 1\nsegments:\n  - {name: A}\n  - {name: A}\n");
  const Result r = RunKinefit("model show " + (dir / "m.yaml").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("m.yaml:4: duplicate segment name 'A'"));
}

TEST(Cli, SynthThenIkOnItsOutput) {
  const auto dir = Temp("pipeline");
  Result r = RunKinefit("synth --model lower-limb --sensors v1-markers --motion sit-down --rate 50 -o " +
                        (dir / "data").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("15 sensors x 301 frames at 50 Hz"));
  r = RunKinefit("ik --model lower-limb --sensors v1-markers --data " + (dir / "data").string() + " -o " +
                 (dir / "ik").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"joint_angles.mot", "joint_angles.csv", "segment_poses.csv", "sensor_errors.csv", "frames.csv",
                        "summary.json"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / "ik" / f)) << f;
  }
  const std::string summary = kinefit::ReadFile(dir / "ik" / "summary.json");
  EXPECT_THAT(summary, HasSubstr("\"frames\": 301"));
  EXPECT_THAT(summary, HasSubstr("\"failed_frames\": 0"));
  EXPECT_THAT(summary, HasSubstr("angle_error_rms_deg"));
  // The offline smoother: a prior on every frame.
  r = RunKinefit("ik --sensors v1-markers --smooth 0.5 --no-report --data " + (dir / "data").string() + " -o " +
                 (dir / "smooth").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  r = RunKinefit("ik --sensors v1-markers --smooth -1 --data " + (dir / "data").string() + " -o " + (dir / "bad").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("--smooth: '-1' is not a number from 0 to 180 degrees per frame"));
  EXPECT_FALSE(std::filesystem::exists(dir / "bad" / "summary.json"));
  // A reference whose columns are not the model's joint angles fails before the solve.
  kinefit::WriteFileAtomic(dir / "other.mot", "other\nversion=1\nnRows=2\nnColumns=2\ninDegrees=yes\nendheader\ntime\telbow_flexion_r\n0\t1\n1\t2\n");
  r = RunKinefit("ik --sensors v1-markers --reference " + (dir / "other.mot").string() + " --data " + (dir / "data").string() +
                 " -o " + (dir / "ref").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("other.mot: no column is one of model 'lower-limb''s joint angles (hip_flexion_l"));
  EXPECT_FALSE(std::filesystem::exists(dir / "ref" / "summary.json"));
}

TEST(Cli, BadOptionsExitWithClearMessages) {
  const auto dir = Temp("bad");
  Result r = RunKinefit("synth --misplace LFoot2:30,0 -o " + dir.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--misplace 'LFoot2:30,0': expected SENSOR:dx,dy,dz"));
  r = RunKinefit("synth --dropout Nope:1-2 -o " + dir.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--dropout: unknown sensor 'Nope'"));
  EXPECT_FALSE(std::filesystem::exists(dir / "measurements.tsv"));  // nothing half-written
  r = RunKinefit("ik --sensors v1-markers --data /nonexistent -o " + dir.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("/nonexistent"));
  r = RunKinefit("frobnicate");
  EXPECT_EQ(r.exit_code, 2);
}

TEST(Cli, IkRefusesUnderdeterminedSensorsUnlessAllowed) {
  const auto dir = Temp("underdetermined");
  ASSERT_EQ(RunKinefit("synth --without LFoot2 -o " + (dir / "data").string()).exit_code, 0);
  Result r = RunKinefit("ik --sensors v1-markers --data " + (dir / "data").string() + " -o " + (dir / "ik").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--lock LAnkle:"));
  r = RunKinefit("ik --sensors v1-markers --allow-underdetermined --data " + (dir / "data").string() + " -o " +
                 (dir / "ik").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

TEST(Cli, RunCalibratesThenTracksEveryTrial) {
  // A virtual subject (longer legs, markers displaced) records the three exercises and two
  // trials; `run` calibrates the generic model and tracks both with it. 25 Hz keeps it quick.
  const auto dir = Temp("run");
  // Bryant angles (truth and tracking): they measure each joint from the reference
  // posture, so the ~2° bound is about the calibration, not about how the calibrated
  // segment frames sit against the subject's (the clinical angles add that: 2.3° RMS
  // ankle inversion).
  const std::string synth = "synth --model virtual-subject --rate 25 --noise-mm 1 --angles bryant ";
  std::string calibration, trials;
  for (const char* m : {"calib-hips", "calib-knees", "calib-ankles"}) {
    const Result r = RunKinefit(synth + "--motion " + m + " -o " + (dir / m).string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    calibration += " " + (dir / m).string();
  }
  for (const char* t : {"trial-a", "trial-b"}) {
    const Result r = RunKinefit(synth + "--motion sit-down --seed " + std::to_string(t[6]) + " -o " + (dir / t).string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    trials += " " + (dir / t).string();
  }
  const auto out = dir / "out";
  Result r = RunKinefit("run --model lower-limb --sensors v3-clusters --calibration" + calibration + " --data" + trials +
                        " -o " + out.string() + " --no-report --angles bryant");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("LKnee    ok"));
  EXPECT_THAT(r.output, HasSubstr("tracking " + (dir / "trial-b").string()));
  EXPECT_TRUE(std::filesystem::exists(out / "subject.yaml"));
  const auto cal = nlohmann::json::parse(kinefit::ReadFile(out / "calibration.json"));
  EXPECT_EQ(cal["joints"].size(), 6u);
  for (const char* t : {"trial-a", "trial-b"}) {
    EXPECT_TRUE(std::filesystem::exists(out / t / "calibration.json")) << "for the report's calibration table";
    const auto summary = nlohmann::json::parse(kinefit::ReadFile(out / t / "summary.json"));
    EXPECT_EQ(summary["failed_frames"], 0);
    // Against truth.mot beside each trial: the calibrated model tracks within ~2° (the
    // generic model would be ~10° off; tests/calibration/end_to_end_test.cc).
    ASSERT_EQ(summary["joints"].size(), 18u);
    for (const auto& [axis, e] : summary["joints"].items()) EXPECT_LT(e["angle_error_rms_deg"].get<double>(), 2.0) << t << " " << axis;
  }
  // Two trials with one name would overwrite each other's outputs.
  r = RunKinefit("run --sensors v3-clusters --calibration" + calibration + " --data " + (dir / "trial-a").string() + " " +
                 (dir / "trial-a").string() + "/ -o " + out.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("two trials are named 'trial-a'"));
}

}  // namespace


// synth's truth and ik's output name the same clinical angles (issue 14): on exact data
// ik recovers every one; --angles bryant writes the raw Bryant axes instead, and the
// comparison with the (clinical) truth still works.
TEST(Cli, SynthThenIkGivesTheTruthsClinicalAngles) {
  const auto dir = Temp("clinical");
  ASSERT_EQ(RunKinefit("synth --sensors v1-markers --rate 25 -o " + (dir / "synth").string()).exit_code, 0);
  const kinefit::io::NumericTable truth = kinefit::io::ReadSto(dir / "synth" / "truth.mot");
  ASSERT_GE(truth.Column("knee_angle_l"), 0);
  // The sit-down trial flexes the knees to about 90° (positive: flexion).
  EXPECT_GT(truth.values.col(truth.Column("knee_angle_l")).maxCoeff(), 80.0);
  Result r = RunKinefit("ik --sensors v1-markers --no-report --data " + (dir / "synth").string() + " -o " + (dir / "ik").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const kinefit::io::NumericTable mine = kinefit::io::ReadSto(dir / "ik" / "joint_angles.mot");
  ASSERT_EQ(mine.labels, truth.labels);
  ASSERT_EQ(mine.values.rows(), truth.values.rows());
  for (std::size_t k = 0; k < mine.labels.size(); ++k) {
    const auto c = static_cast<Eigen::Index>(k);
    // Consistent data: the solver's tolerance (1e-6 m) is ~1e-4° at the shortest lever arm.
    EXPECT_LT((mine.values.col(c) - truth.values.col(c)).cwiseAbs().maxCoeff(), 1e-3) << mine.labels[k];
  }
  const auto summary = nlohmann::json::parse(kinefit::ReadFile(dir / "ik" / "summary.json"));
  ASSERT_TRUE(summary["joints"].contains("hip_adduction_r"));
  EXPECT_EQ(summary["joints"].size(), 18u);
  r = RunKinefit("ik --sensors v1-markers --no-report --angles bryant --data " + (dir / "synth").string() + " -o " + (dir / "bryant").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const kinefit::io::NumericTable bryant = kinefit::io::ReadSto(dir / "bryant" / "joint_angles.mot");
  EXPECT_GE(bryant.Column("LKnee_1"), 0);
  EXPECT_LT(bryant.Column("knee_angle_l"), 0);
  // Knee flexion is the negative Bryant 1-angle of the built-in frames (docs/notation.md).
  EXPECT_LT((bryant.values.col(bryant.Column("LKnee_1")) + mine.values.col(mine.Column("knee_angle_l"))).cwiseAbs().maxCoeff(), 1e-9);
  const auto bsummary = nlohmann::json::parse(kinefit::ReadFile(dir / "bryant" / "summary.json"));
  EXPECT_TRUE(bsummary["joints"].contains("knee_angle_l")) << "compared with the truth in the truth's columns";
  r = RunKinefit("ik --sensors v1-markers --angles euler --data " + (dir / "synth").string() + " -o " + (dir / "bad").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("--angles"));
}

// Issue 11's golden output: joint_angles.mot of a noisy trial with a dropout and a knee
// lock, written by kinefit before the general-joint core (ball joints only), must come out
// the same from the general core: the refactor changes nothing it should not. The file
// keeps 12 significant digits, so 1e-8° is a few units in its last place.
TEST(Cli, GeneralCoreReproducesTheBallJointGoldenOutput) {
  const auto dir = Temp("golden");
  ASSERT_EQ(RunKinefit("synth --model lower-limb --sensors v1-markers --motion sit-down --rate 50 --noise-mm 1 "
                       "--dropout LThigh1:3.0-3.5 --seed 7 -o " + (dir / "synth").string()).exit_code, 0);
  // The golden file holds the Bryant angles (ik's output before the clinical angles).
  const Result r = RunKinefit("ik --model lower-limb --sensors v1-markers --data " + (dir / "synth").string() +
                              " --lock LKnee:3 --angles bryant --no-report -o " + (dir / "ik").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const kinefit::io::NumericTable mine = kinefit::io::ReadSto(dir / "ik" / "joint_angles.mot");
  const kinefit::io::NumericTable gold =
      kinefit::io::ReadSto(std::filesystem::path(KINEFIT_SOURCE_DIR) / "tests/data/golden/sit-down-v1-noisy-lock.mot");
  ASSERT_EQ(mine.labels, gold.labels);
  ASSERT_EQ(mine.values.rows(), gold.values.rows());
  EXPECT_LT((mine.values - gold.values).cwiseAbs().maxCoeff(), 1e-8);
}
namespace {

// OpenSim's gait2354 example (setup, model, walk, OpenSim's result) in ../shared/data.
const std::filesystem::path kGait2354 = std::filesystem::path(KINEFIT_SHARED_DIR) / "data/gait/opensim-gait2354";

// The drop-in command on OpenSim's own setup: OpenSim's files come out, and the .mot has
// OpenSim's header and columns (those of OpenSim's result for the same setup).
TEST(Cli, IkRunsAnOpenSimSetup) {
  const auto& shared = kGait2354;
  if (!std::filesystem::exists(shared)) GTEST_SKIP() << "../shared/data not found: " << shared.string();
  const auto out = Temp("osim_ik");
  const Result r = RunKinefit("ik --setup " + (shared / "subject01_Setup_IK.xml").string() + " -o " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("73 frames, 31 markers, 4 coordinate tasks"));
  const std::string ours = kinefit::ReadFile(out / "subject01_walk1_ik.mot");
  const std::string theirs = kinefit::ReadFile(shared / "subject01_walk1_ik.mot");
  auto header = [](const std::string& text) {  // up to and including the column labels
    const auto end = text.find('\n', text.find("endheader\n") + 10);
    std::string h = text.substr(0, end);
    h.erase(std::remove(h.begin(), h.end(), '\r'), h.end());
    // blank lines aside (OpenSim writes some), the header lines must match
    std::string compact;
    for (std::size_t a = 0, b; a < h.size(); a = b + 1) {
      b = h.find('\n', a);
      if (b == std::string::npos) b = h.size();
      if (b > a) compact += h.substr(a, b - a) + "\n";
    }
    return compact;
  };
  EXPECT_EQ(header(ours), header(theirs));
  EXPECT_TRUE(std::filesystem::exists(out / "subject01_ik_marker_errors.sto"));
  EXPECT_FALSE(std::filesystem::exists(out / "subject01_ik_model_marker_locations.sto"));  // report_marker_locations false
  const auto summary = nlohmann::json::parse(kinefit::ReadFile(out / "summary.json"));
  EXPECT_NEAR(summary["opensim"]["marker_rms_mean_m"].get<double>(), 0.0219, 0.0002);
  EXPECT_EQ(summary["opensim"]["frames_not_converged"].get<int>(), 0);
  // Provenance: the setup and the marker file it names, with their hashes; the CSVs' first line.
  const auto& inputs = summary["provenance"]["inputs"];
  EXPECT_TRUE(inputs.contains((shared / "subject01_Setup_IK.xml").string())) << inputs.dump();
  EXPECT_EQ(inputs.size(), 3u) << inputs.dump();  // the setup, its marker file and its model
  EXPECT_EQ(kinefit::ReadFile(out / "segment_poses.csv").rfind("# kinefit run " + summary["run_id"].get<std::string>() + "; provenance: {", 0), 0u);
  // kinefit's outputs and report beside OpenSim's, as one set; `report DIR` re-renders it.
  for (const char* f : {"report.html", "segment_poses.csv", "sensor_errors.csv", "frames.csv", "model.yaml", "manifest.json"}) {
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
  }
  EXPECT_THAT(kinefit::ReadFile(out / "report.html"), HasSubstr("knee_angle_r"));
  const Result again = RunKinefit("report " + out.string());
  EXPECT_EQ(again.exit_code, 0) << again.output;
}

// A setup whose output_motion_file is one of kinefit's own file names is refused before
// any work (exit 1, naming the setup's line), so neither file replaces the other.
TEST(Cli, IkRefusesAMotionFileNamedLikeKinefitsOwnOutput) {
  const auto& shared = kGait2354;
  if (!std::filesystem::exists(shared)) GTEST_SKIP() << "../shared/data not found: " << shared.string();
  std::string xml = kinefit::ReadFile(shared / "subject01_Setup_IK.xml");
  auto replace = [&xml](const std::string& from, const std::string& to) {
    const auto at = xml.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    xml.replace(at, from.size(), to);
  };
  replace("subject01_simbody.osim</model_file>", (shared / "subject01_simbody.osim").string() + "</model_file>");
  replace("subject01_walk1.trc</marker_file>", (shared / "subject01_walk1.trc").string() + "</marker_file>");
  replace("subject01_walk1_ik.mot</output_motion_file>", "joint_angles.mot</output_motion_file>");
  const auto dir = Temp("osim_ik_collision");
  std::filesystem::create_directories(dir);
  const auto setup = dir / "setup.xml";
  kinefit::WriteFileAtomic(setup, xml);
  const auto out = dir / "run";
  const Result r = RunKinefit("ik --setup " + setup.string() + " -o " + out.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("setup.xml:249: <output_motion_file> 'joint_angles.mot' is the name of one of kinefit's own outputs"));
  EXPECT_FALSE(std::filesystem::exists(out / "joint_angles.mot"));
}

TEST(Cli, IkTimeRangeOverridesTheSetups) {
  const auto& shared = kGait2354;
  if (!std::filesystem::exists(shared)) GTEST_SKIP() << "../shared/data not found: " << shared.string();
  const auto setup = (shared / "subject01_Setup_IK.xml").string();
  const Result r = RunKinefit("ik --setup " + setup + " --time-range 0.5 0.6 -o " + Temp("osim_ik_range").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("7 frames, 31 markers"));  // 60 Hz: frames 30..36
  const Result bad = RunKinefit("ik --setup " + setup + " --time-range 0.7 0.6 -o " + Temp("osim_ik_range").string());
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_THAT(bad.output, HasSubstr("--time-range takes two times in seconds, start ≤ end"));
}

// OpenSense's tutorial setups, unchanged: imu-place writes the model with the IMU frames,
// ik --setup on the IMU IK setup (dispatched on its root element) tracks the walk with it.
TEST(Cli, ImuPlaceThenIkRunTheOpenSenseSetups) {
  const auto d = std::filesystem::path(KINEFIT_SHARED_DIR) / "data/imu/opensense";
  if (!std::filesystem::exists(d)) GTEST_SKIP() << "../shared/data not found: " << d.string();
  const auto place = Temp("imu_place"), ik = Temp("imu_ik");
  const Result p = RunKinefit("imu-place --setup " + (d / "imuPlacer_Setup.xml").string() + " --model " +
                              (d / "Rajagopal2015_opensense.osim").string() + " -o " + place.string());
  ASSERT_EQ(p.exit_code, 0) << p.output;
  EXPECT_THAT(p.output, HasSubstr("placed 8 IMUs"));
  const auto model = place / "calibrated_Rajagopal2015_opensense.osim";
  EXPECT_THAT(kinefit::ReadFile(model), HasSubstr("<PhysicalOffsetFrame name=\"tibia_r_imu\">"));
  const Result r = RunKinefit("ik --setup " + (d / "imuInverseKinematics_Setup.xml").string() + " --model " + model.string() +
                              " -o " + ik.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("651 frames, 8 IMUs"));
  EXPECT_THAT(r.output, HasSubstr("0 not converged"));
  EXPECT_THAT(r.output, HasSubstr("pelvis_tx, pelvis_ty, pelvis_tz"));  // flagged: held
  const auto mot = kinefit::io::ReadSto(ik / "walking_motion.sto");  // the setup's output_motion_file
  EXPECT_TRUE(mot.in_degrees);
  EXPECT_EQ(mot.time_s.front(), 10.5);
  EXPECT_FALSE(std::filesystem::exists(ik / "_orientationErrors.sto"));  // report_errors false
  const auto summary = nlohmann::json::parse(kinefit::ReadFile(ik / "summary.json"));
  EXPECT_EQ(summary["frames_not_converged"].get<int>(), 0);
  // Without a model the setup (which names none) cannot run: the message says what to give.
  const Result bare = RunKinefit("ik --setup " + (d / "imuInverseKinematics_Setup.xml").string() + " -o " + ik.string());
  EXPECT_EQ(bare.exit_code, 1) << bare.output;
  EXPECT_THAT(bare.output, HasSubstr("--model"));
  // Each setup given to the other command says which one runs it.
  const Result swapped = RunKinefit("ik --setup " + (d / "imuPlacer_Setup.xml").string() + " -o " + ik.string());
  EXPECT_EQ(swapped.exit_code, 1) << swapped.output;
  EXPECT_THAT(swapped.output, HasSubstr("kinefit imu-place --setup"));
}

TEST(Cli, IkSetupWithAMissingDataFileNamesTheOverride) {
  const auto& shared = kGait2354;
  if (!std::filesystem::exists(shared)) GTEST_SKIP() << "../shared/data not found: " << shared.string();
  const Result r = RunKinefit("ik --setup " + (shared / "subject01_Setup_IK.xml").string() + " --data nowhere.trc -o " +
                              Temp("osim_ik_bad").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("marker file 'nowhere.trc' does not exist"));
}

// synth on an .osim and an OpenSim motion, then ik on its markers without a setup: the
// motion comes back (consistent data, so OpenSim's objective is 0 at the truth).
// gait2354 and gait2392 (its own .mot is a valid motion of its model).
class CliOpenSimSynth : public ::testing::TestWithParam<const char*> {};

TEST_P(CliOpenSimSynth, SynthAnOpenSimMotionThenIkRecoversIt) {
  const auto shared = std::filesystem::path(KINEFIT_SHARED_DIR) / "data" / GetParam();
  if (!std::filesystem::exists(shared)) GTEST_SKIP() << "../shared/data not found: " << shared.string();
  const std::string name = shared.filename().string();
  const auto syn = Temp("osim_synth_" + name), out = Temp("osim_synth_ik_" + name);
  const std::string model = (shared / "subject01_simbody.osim").string();
  Result r = RunKinefit("synth --model " + model + " --motion " + (shared / "subject01_walk1_ik.mot").string() + " -o " + syn.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = RunKinefit("ik --model " + model + " --data " + (syn / "markers.trc").string() + " -o " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const kinefit::io::NumericTable truth = kinefit::io::ReadSto(syn / "truth.mot");
  const kinefit::io::NumericTable ik = kinefit::io::ReadSto(out / "markers_ik.mot");
  ASSERT_EQ(ik.time_s.size(), truth.time_s.size());
  ASSERT_EQ(ik.labels.size(), 23u);
  for (std::size_t k = 0; k < ik.labels.size(); ++k) {
    const int c = truth.Column(ik.labels[k]);
    ASSERT_GE(c, 0) << ik.labels[k];
    const bool metres = ik.labels[k] == "pelvis_tx" || ik.labels[k] == "pelvis_ty" || ik.labels[k] == "pelvis_tz";
    const double worst = (ik.values.col(static_cast<Eigen::Index>(k)) - truth.values.col(c)).cwiseAbs().maxCoeff();
    EXPECT_LT(worst, metres ? 1e-9 : 1e-6) << ik.labels[k];  // issue 12: 1e-9 m, 1e-6°
  }
}

INSTANTIATE_TEST_SUITE_P(Models, CliOpenSimSynth, ::testing::Values("gait/opensim-gait2354", "opensim/gait2392"),
                         [](const auto& info) { return std::string(info.param).find("2392") != std::string::npos ? "Gait2392" : "Gait2354"; });

}  // namespace
