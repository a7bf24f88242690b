// Everyday options and provenance (issue 14): --time-range and --lowpass on kinefit's own
// tracking, the provenance in summary.json and the .mot header, `model list`, built-ins in
// --help, trailing slashes, a calibrated model named after its subject; --fill, --verbose,
// calibrate's option errors by flag.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <sstream>

#include "faults/fault_util.h"
#include "kinefit/io/sto.h"
#include "kinefit/io/trc.h"

namespace kinefit::faults {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

class Options : public SynthTrialSuite {};

TEST_F(Options, TimeRangeTracksOnlyThoseFrames) {
  const fs::path out = dir_ / "ik";
  const Outcome r = Run({"ik", "--sensors", "v1-markers", "--no-report", "--data", (base_ / "data").string(), "--time-range",
                         "0.98", "2.02", "-o", out.string()});
  ASSERT_EQ(r.code, 0) << r.output;
  const io::NumericTable mot = io::ReadSto(out / "joint_angles.mot");
  ASSERT_EQ(mot.time_s.size(), 26u);  // 1.00, 1.04, ..., 2.00 at 25 Hz
  EXPECT_NEAR(mot.time_s.front(), 1.0, 1e-9);
  EXPECT_NEAR(mot.time_s.back(), 2.0, 1e-9);
  const Outcome empty = Run({"ik", "--sensors", "v1-markers", "--data", (base_ / "data").string(), "--time-range", "50", "60",
                             "-o", (dir_ / "none").string()});
  EXPECT_EXIT_CODE(empty, 1);
  EXPECT_THAT(empty.output, HasSubstr("no frame of the trial lies in it (the trial runs from 0 s to 6 s)"));
}

TEST_F(Options, ConvertTimeRangeKeepsOnlyThoseFrames) {
  const Outcome r = Run({"convert", (base_ / "data").string(), (dir_ / "cut.trc").string(), "--time-range", "0.98", "2.02"});
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("26 of 151 frames"));
  const io::MarkerTable t = io::ReadTrc(dir_ / "cut.trc");
  ASSERT_EQ(t.time_s.size(), 26u);
  EXPECT_NEAR(t.time_s.front(), 1.0, 1e-9);
  EXPECT_NEAR(t.time_s.back(), 2.0, 1e-9);
}

TEST_F(Options, ProvenanceInSummaryAndMotHeader) {
  const fs::path out = dir_ / "ik";
  const Outcome r = Run({"ik", "--sensors", "v1-markers", "--no-report", "--lowpass", "6", "--data", (base_ / "data").string(),
                         "-o", out.string()});
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("note: low-pass: markers filtered with a zero-lag 4th-order Butterworth, cutoff 6 Hz at 25 Hz"));
  const nlohmann::json p = nlohmann::json::parse(Slurp(out / "summary.json")).at("provenance");
  EXPECT_EQ(p.at("version").get<std::string>(), KINEFIT_VERSION_FOR_TESTS);
  EXPECT_THAT(p.at("command").get<std::string>(), StartsWith("kinefit ik --sensors v1-markers --no-report --lowpass 6 --data "));
  EXPECT_EQ(p.at("model").get<std::string>(), "lower-limb");
  EXPECT_EQ(p.at("options").at("lowpass_hz").get<double>(), 6.0);
  // The data's hash is that of the measurements file the run read.
  EXPECT_EQ(p.at("inputs").at((base_ / "data").string()).get<std::string>(),
            "fnv1a64:" + Fnv1a64(Slurp(base_ / "data" / "measurements.tsv")));
  const io::NumericTable mot = io::ReadSto(out / "joint_angles.mot");
  ASSERT_NE(mot.HeaderValue("kinefit_command"), nullptr);
  EXPECT_EQ(*mot.HeaderValue("kinefit_command"), p.at("command").get<std::string>());
  ASSERT_NE(mot.HeaderValue("kinefit_version"), nullptr);
  EXPECT_EQ(*mot.HeaderValue("kinefit_version"), KINEFIT_VERSION_FOR_TESTS);
}

TEST_F(Options, ModelListAndHelpNameTheBuiltins) {
  const Outcome list = Run({"model", "list"});
  ASSERT_EQ(list.code, 0) << list.output;
  EXPECT_THAT(list.output, HasSubstr("built-in models: "));
  EXPECT_THAT(list.output, HasSubstr("lower-limb"));
  EXPECT_THAT(list.output, HasSubstr("v1-markers"));
  EXPECT_THAT(list.output, HasSubstr("gait2354"));
  const Outcome help = Run({"ik", "--help"});
  EXPECT_EQ(help.code, 0);
  EXPECT_THAT(help.output, HasSubstr("built-in sensor maps: "));
  EXPECT_THAT(help.output, HasSubstr("--lowpass"));
  EXPECT_THAT(help.output, HasSubstr("--strict"));
}

TEST_F(Options, QuietPrintsOnlyWarnings) {
  const Outcome r = Run({"ik", "--sensors", "v1-markers", "--no-report", "--quiet", "--data", (base_ / "data").string(), "-o",
                         (dir_ / "ik").string()});
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.output, "");
  EXPECT_TRUE(fs::exists(dir_ / "ik" / "summary.json"));
}

TEST_F(Options, CalibratedModelIsNamedAfterItsSubjectAndTrailingSlashesKeepNames) {
  for (const char* motion : {"calib-hips", "calib-knees", "calib-ankles"}) {
    const Outcome s = Run({"synth", "--model", "virtual-subject", "--sensors", "v3-clusters", "--motion", motion, "--rate", "50",
                           "-o", (dir_ / motion).string()});
    ASSERT_EQ(s.code, 0) << s.output;
  }
  const Outcome r = Run({"calibrate", "--model", "lower-limb", "--sensors", "v3-clusters", "--data", (dir_ / "calib-hips").string() + "/",
                         (dir_ / "calib-knees").string() + "/", (dir_ / "calib-ankles").string() + "/", "-o",
                         (dir_ / "anna.yaml").string(), "--json", (dir_ / "calibration.json").string()});
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(Slurp(dir_ / "anna.yaml"), HasSubstr("name: anna"));
  const std::string json = Slurp(dir_ / "calibration.json");
  EXPECT_THAT(json, HasSubstr("\"calib-hips\""));
  EXPECT_THAT(json, HasSubstr("\"calib-ankles\""));
}

// The cells of a CLI output CSV after its provenance line and header: rows of text cells.
std::vector<std::vector<std::string>> CsvRows(const std::string& text, std::vector<std::string>* header) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.starts_with("#")) continue;
    std::vector<std::string> cells;
    std::istringstream l(line);
    for (std::string c; std::getline(l, c, ',');) cells.push_back(c);
    if (header->empty()) *header = std::move(cells);
    else rows.push_back(std::move(cells));
  }
  return rows;
}

// The subject out of the capture volume for 0.4 s while sitting down (every marker gone,
// 2.0 s to 2.4 s), data in a folder named "nan" (a word in the provenance, not a number):
// the gap's frames are flagged `filled`; the default carries the posture on at its last
// velocity (no zeros, no swings: the knee on the line through the last two frames with
// markers, measured within 0.005°, while it bends 14° in the gap), --fill nan writes NaN
// rows, and the report and the manifest are still written.
TEST_F(Options, SubjectOutOfTheVolumeIsHeldOrNaN) {
  std::vector<std::string> synth{"synth", "--sensors", "v1-markers", "--rate", "25", "-o", (dir_ / "nan").string()};
  for (const char* m : {"Pelvis1", "Pelvis2", "Pelvis3", "LThigh1", "LThigh2", "RThigh1", "RThigh2", "LLowerLeg1", "LLowerLeg2",
                        "RLowerLeg1", "RLowerLeg2", "LFoot1", "LFoot2", "RFoot1", "RFoot2"}) {
    synth.insert(synth.end(), {"--dropout", std::string(m) + ":2.0-2.4"});
  }
  ASSERT_EQ(Run(synth).code, 0);
  const auto in_gap = [](double t) { return t > 2.0 - 1e-9 && t < 2.4 + 1e-9; };
  for (const char* fill : {"hold", "nan"}) {
    const fs::path out = dir_ / (std::string("out_") + fill);
    const Outcome r = Run({"ik", "--sensors", "v1-markers", "--fill", fill, "--data", (dir_ / "nan").string(), "-o", out.string()});
    ASSERT_TRUE(r.code == 0 || r.code == 4) << r.output;
    EXPECT_THAT(r.output, HasSubstr("frames had a segment without enough sensors")) << fill;
    std::vector<std::string> fh, ah;
    const auto frames = CsvRows(Slurp(out / "frames.csv"), &fh), angles = CsvRows(Slurp(out / "joint_angles.csv"), &ah);
    ASSERT_EQ(fh.back(), "filled");
    ASSERT_EQ(frames.size(), 151u);
    ASSERT_EQ(angles.size(), 151u);
    const std::size_t knee = static_cast<std::size_t>(std::find(ah.begin(), ah.end(), "knee_angle_r") - ah.begin());
    ASSERT_LT(knee, ah.size());
    int filled = 0;
    double t1 = 0.0, t2 = 0.0, knee1_deg = 0.0, knee2_deg = 0.0;  // the last two frames with markers
    for (std::size_t f = 0; f < frames.size(); ++f) {
      const double t = std::stod(frames[f][0]);
      EXPECT_EQ(frames[f].back() == "1", in_gap(t)) << fill << " t = " << t;
      filled += frames[f].back() == "1";
      if (!in_gap(t)) {
        t1 = t2, knee1_deg = knee2_deg, t2 = t, knee2_deg = std::stod(angles[f][knee]);
        continue;
      }
      if (std::string(fill) == "nan") {
        for (std::size_t c = 1; c < angles[f].size(); ++c) EXPECT_EQ(angles[f][c], "NaN") << t;
      } else {
        EXPECT_NEAR(std::stod(angles[f][knee]), knee2_deg + (knee2_deg - knee1_deg) / (t2 - t1) * (t - t2), 0.05) << t;
      }
    }
    EXPECT_EQ(filled, 11) << fill;  // 2.00 to 2.40 s at 25 Hz
    const nlohmann::json summary = nlohmann::json::parse(Slurp(out / "summary.json"));
    EXPECT_EQ(summary.at("fill"), fill);
    EXPECT_EQ(summary.at("provenance").at("options").at("fill"), fill);
    EXPECT_TRUE(fs::exists(out / "report.html")) << r.output;
    EXPECT_THAT(Slurp(out / "manifest.json"), HasSubstr("joint_angles.csv"));
  }
}

TEST_F(Options, VerboseShowsStagesAndProgressAlsoWhenPiped) {
  const std::vector<std::string> ik{"ik", "--sensors", "v1-markers", "--no-report", "--rate", "200", "--data", (base_ / "data").string()};
  auto with = [&](std::vector<std::string> extra, const char* out) {
    std::vector<std::string> args = ik;
    args.insert(args.end(), extra.begin(), extra.end());
    args.insert(args.end(), {"-o", (dir_ / out).string()});
    return Run(args);
  };
  const Outcome verbose = with({"--verbose"}, "verbose");
  ASSERT_EQ(verbose.code, 0) << verbose.output;
  EXPECT_THAT(verbose.output, HasSubstr(" s] reading the model and the measurements\n"));
  EXPECT_THAT(verbose.output, HasSubstr(" s] solving the frames and writing the outputs\n"));
  EXPECT_THAT(verbose.output, HasSubstr("tracking: frame 1000 of 1201 (83 %)\n"));  // 6 s at 200 Hz
  // Piped without --verbose: no progress lines.
  const Outcome plain = with({}, "plain");
  ASSERT_EQ(plain.code, 0) << plain.output;
  EXPECT_THAT(plain.output, Not(HasSubstr("tracking: frame")));
  EXPECT_THAT(plain.output, Not(HasSubstr(" s] ")));
  EXPECT_EXIT_CODE(with({"--verbose", "--quiet"}, "both"), 2);
}

// Calibration options out of range are refused by the option's name, not the library
// field behind it (CalibrationOptions.epsilon_k_m ...).
TEST_F(Options, CalibrateOptionErrorsNameTheFlag) {
  for (const auto& [flag, value] : std::vector<std::pair<std::string, std::string>>{
           {"--epsilon-k", "-1"}, {"--reference-duration", "0"}, {"--min-rotation-change", "-5"}, {"--refine-frames", "1"},
           {"--refine-iterations", "-1"}, {"--leg-length-mm", "nan"}}) {
    const Outcome r = Run({"calibrate", "--data", (base_ / "data").string(), "-o", (dir_ / "s.yaml").string(), flag, value});
    EXPECT_EXIT_CODE(r, 2);
    EXPECT_THAT(r.output, HasSubstr(flag)) << flag;
    EXPECT_THAT(r.output, Not(HasSubstr("CalibrationOptions"))) << flag;
  }
}

}  // namespace
}  // namespace kinefit::faults
