// `kinefit calibrate` end to end, in a harness that handles errors as main.cc does.
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <unistd.h>

#include "calib_test_util.h"
#include "kinefit/common/error.h"
#include "kinefit/common/file_id.h"
#include "kinefit/common/files.h"

namespace kinefit::cli {
void RegisterCalibrateCommand(CLI::App& app);
// main.cc records the command line (cli_util.cc); this harness has a fixed one.
const std::string& CommandLine() {
  static const std::string line = "kinefit calibrate (test harness)";
  return line;
}
}

namespace kinefit::test {
namespace {

namespace fs = std::filesystem;

struct CliRun {
  int code = 0;
  std::string error;
};

CliRun Kinefit(std::vector<std::string> args) {
  CLI::App app{"kinefit"};
  app.require_subcommand(1);
  cli::RegisterCalibrateCommand(app);
  args.insert(args.begin(), "kinefit");
  std::vector<char*> argv;
  for (std::string& s : args) argv.push_back(s.data());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError& e) {
    return {app.exit(e) == 0 ? 0 : 2, e.what()};
  } catch (const InputError& e) {
    return {1, e.what()};
  }
  return {};
}

class CalibrateCommand : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // ctest runs each test as its own process, in parallel: one directory per process.
    dir_ = fs::temp_directory_path() / ("kinefit_calibrate_cli_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    const Model truth = Subject("v2-combined");
    for (const std::string& motion : ThreeExercises()) {
      const SynthResult r = Synthesize(truth, SampleBuiltinMotion(motion, truth, 25.0), {});
      WriteSynthOutputs(dir_ / motion, truth, r);
    }
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static fs::path dir_;
};
fs::path CalibrateCommand::dir_;

TEST_F(CalibrateCommand, WritesTheSubjectModelAndTheJson) {
  const fs::path out = dir_ / "subject.yaml", json = dir_ / "calibration.json";
  const CliRun r = Kinefit({"calibrate", "--model", "lower-limb", "--sensors", "v2-combined", "--data", (dir_ / "calib-hips").string(),
                         (dir_ / "calib-knees").string(), (dir_ / "calib-ankles" / "measurements.tsv").string(), "-o",
                         out.string(), "--json", json.string(), "--name", "subject-1"});
  ASSERT_EQ(r.code, 0) << r.error;
  const Model m = LoadModel(out.string());
  EXPECT_EQ(m.name(), "subject-1");
  EXPECT_NEAR(m.segments()[m.FindSegment("LThigh")].length_m, 0.45, 1e-6);
  const nlohmann::json j = nlohmann::json::parse(ReadFile(json));
  EXPECT_EQ(j["joints"].size(), 6u);
  EXPECT_EQ(j["exercises"][2]["name"], "measurements.tsv");
  EXPECT_EQ(j["joints"][0]["verdict"], "ok");
  // Provenance (issue 14): version, command line, model, every input file with its hash,
  // the settings; the same record as a comment line of the subject model.
  const nlohmann::json& p = j["provenance"];
  EXPECT_EQ(p["version"], KINEFIT_VERSION);
  EXPECT_EQ(p["command"], "kinefit calibrate (test harness)");
  EXPECT_EQ(p["model"], "lower-limb");
  const std::string tsv = (dir_ / "calib-ankles" / "measurements.tsv").string();
  EXPECT_EQ(p["inputs"][tsv], HashFile(tsv));
  EXPECT_EQ(p["inputs"][(dir_ / "calib-hips").string()], HashFile(dir_ / "calib-hips" / "measurements.tsv"));
  EXPECT_EQ(p["inputs"].size(), 3u) << p.dump() << ": the three --data inputs; built-in model and sensors are named by the version";
  EXPECT_EQ(p["options"]["frame_selection"], "rotation");
  EXPECT_EQ(p["options"]["refine"], true);
  const std::string yaml = ReadFile(out);
  const auto at = yaml.find("# kinefit_provenance: ");
  ASSERT_NE(at, std::string::npos) << yaml.substr(0, 400);
  const std::string line = yaml.substr(at + 22, yaml.find('\n', at) - at - 22);
  EXPECT_EQ(nlohmann::json::parse(line), p);
}

TEST_F(CalibrateCommand, ErrorsAreReportedWithNonZeroExit) {
  // Only the hip exercise: knees and ankles never rotate.
  CliRun r = Kinefit({"calibrate", "--sensors", "v2-combined", "--data", (dir_ / "calib-hips").string(), "-o", (dir_ / "x.yaml").string()});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.error.find("too little rotation"), std::string::npos) << r.error;
  EXPECT_FALSE(fs::exists(dir_ / "x.yaml"));
  r = Kinefit({"calibrate", "--sensors", "v2-combined", "--data", (dir_ / "calib-hips").string(), "-o", (dir_ / "x.yaml").string(),
               "--keep-unmoved"});
  EXPECT_EQ(r.code, 0) << r.error;
  r = Kinefit({"calibrate", "--sensors", "v2-combined", "--data", (dir_ / "calib-hips").string(), "-o", (dir_ / "y.yaml").string(),
               "--knee-axis", "sideways"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.error.find("--knee-axis must be hip-line or functional"), std::string::npos) << r.error;
  r = Kinefit({"calibrate", "--sensors", "v2-combined", "--data", (dir_ / "calib-hips").string(), "-o", (dir_ / "y.yaml").string(),
               "--landmark", "LKnee"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.error.find("--landmark 'LKnee': expected JOINT=SENSOR[,SENSOR...]"), std::string::npos) << r.error;
  r = Kinefit({"calibrate", "--sensors", "v2-combined", "--data", (dir_ / "calib-hips").string(), "-o", (dir_ / "y.yaml").string(),
               "--keep-unmoved", "--landmark", "LKnees=LThigh"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.error.find("unknown joint 'LKnees'"), std::string::npos) << r.error;
  r = Kinefit({"calibrate", "--sensors", "v2-combined", "--data", (dir_ / "calib-hips").string(), "-o", (dir_ / "y.yaml").string(),
               "--hinge-tolerance", "2"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.error.find("--hinge-tolerance must lie between 0 and 1"), std::string::npos) << r.error;
  EXPECT_FALSE(fs::exists(dir_ / "y.yaml"));
  // A result that fails a check (here: a 40° threshold between kept frames leaves the
  // hips too few informative frames) is an error, not a model; --accept-problems writes
  // it anyway. The JSON is written for inspection.
  r = Kinefit({"calibrate", "--sensors", "v2-combined", "--data", (dir_ / "calib-hips").string(), "--keep-unmoved",
               "--min-rotation-change", "40", "-o", (dir_ / "z.yaml").string(), "--json", (dir_ / "z.json").string()});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.error.find("calibration is not trustworthy"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("LHip: too few informative frames"), std::string::npos) << r.error;
  EXPECT_FALSE(fs::exists(dir_ / "z.yaml"));
  EXPECT_FALSE(nlohmann::json::parse(ReadFile(dir_ / "z.json"))["trustworthy"].get<bool>());
  r = Kinefit({"calibrate", "--sensors", "v2-combined", "--data", (dir_ / "calib-hips").string(), "--keep-unmoved",
               "--min-rotation-change", "40", "-o", (dir_ / "z.yaml").string(), "--accept-problems"});
  EXPECT_EQ(r.code, 0) << r.error;
  EXPECT_TRUE(fs::exists(dir_ / "z.yaml"));
  // Time ranges per file, and their mistakes.
  const std::vector<std::string> three = {(dir_ / "calib-hips").string(), (dir_ / "calib-knees").string(), (dir_ / "calib-ankles").string()};
  const auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> args{"calibrate", "--sensors", "v2-combined", "--data"};
    args.insert(args.end(), three.begin(), three.end());
    args.insert(args.end(), {"-o", (dir_ / "t.yaml").string(), "--json", (dir_ / "t.json").string()});
    args.insert(args.end(), extra.begin(), extra.end());
    return Kinefit(args);
  };
  r = with({});
  ASSERT_EQ(r.code, 0) << r.error;
  const int ankle_frames = nlohmann::json::parse(ReadFile(dir_ / "t.json"))["exercises"][2]["frames"];
  r = with({"--time-range", "3=0.5:1000"});
  EXPECT_EQ(r.code, 0) << r.error;
  const nlohmann::json t = nlohmann::json::parse(ReadFile(dir_ / "t.json"));
  EXPECT_EQ(t["exercises"][2]["frames"].get<int>(), ankle_frames - 13) << "calib-ankles at 25 Hz without its first 0.5 s";
  // Cut to its first 4.5 s, the knee exercise leaves the right knee 17 informative frames: refused.
  r = with({"--time-range", "2=0:4.5"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.error.find("RKnee: too few informative frames"), std::string::npos) << r.error;
  r = with({"--time-range", "2=50:60"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.error.find("calib-knees: the time range 50.000–60.000 s holds no frame"), std::string::npos) << r.error;
  r = with({"--time-range", "4=0:1"});
  EXPECT_NE(r.error.find("file number must be 1–3"), std::string::npos) << r.error;
  r = with({"--time-range", "0-1"});
  EXPECT_NE(r.error.find("expected T0:T1 or FILE=T0:T1"), std::string::npos) << r.error;
  r = with({"--hip-regression", "LHip=harrington"});
  EXPECT_NE(r.error.find("--hip-regression needs --pelvis-landmarks"), std::string::npos) << r.error;
  r = with({"--hip-regression", "LHip=gauss", "--pelvis-landmarks", "A,B,C"});
  EXPECT_NE(r.error.find("the method must be harrington, davis or bell"), std::string::npos) << r.error;
  r = with({"--hip-regression", "LHip=bell", "--pelvis-landmarks", "LASI,RASI,SACR"});
  EXPECT_NE(r.error.find("'LASI' is not a position sensor (marker)"), std::string::npos) << r.error;
  r = Kinefit({"calibrate", "--sensors", "v2-combined", "-o", (dir_ / "y.yaml").string()});
  EXPECT_EQ(r.code, 2) << "missing --data is a usage error";
  r = Kinefit({"calibrate", "--data", (dir_ / "calib-hips").string(), "-o", (dir_ / "y.yaml").string()});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.error.find("has no sensors"), std::string::npos) << "[" << r.error << "]";
}

}  // namespace
}  // namespace kinefit::test
