// Everyday options and provenance (issue 14): --time-range and --lowpass on kinefit's own
// tracking, the provenance in summary.json and the .mot header, `model list`, built-ins in
// --help, trailing slashes, a calibrated model named after its subject.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "faults/fault_util.h"
#include "kinefit/io/sto.h"
#include "kinefit/io/trc.h"

namespace kinefit::faults {
namespace {

using ::testing::HasSubstr;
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

}  // namespace
}  // namespace kinefit::faults
