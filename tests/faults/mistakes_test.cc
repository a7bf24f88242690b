// Common lab mistakes (issue 14, "No silent wrong answers"), each reproduced on a synth
// trial and run through the kinefit binary: the run must say what is wrong and end with a
// non-zero status, never pass off a wrong result with "failed frames: 0" and status 0.
#include <gmock/gmock.h>

#include <limits>

#include "faults/fault_util.h"
#include "kinefit/io/trc.h"
#include "kinefit/math/types.h"

namespace kinefit::faults {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

constexpr int kInput = 1, kPoorFrames = 4;

class Mistakes : public SynthTrialSuite {
 protected:
  Outcome Ik(const fs::path& data, std::vector<std::string> extra = {}) {
    std::vector<std::string> args{"ik", "--sensors", "v1-markers", "--no-report", "--data", data.string(), "-o",
                                  (dir_ / ("out" + std::to_string(++runs_))).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return RunKinefit(args, dir_ / ("run" + std::to_string(runs_) + ".log"));
  }

  // The synth trial's markers with every position p turned into scale · R · p, written
  // as a TRC whose Units field says `units` (the numbers are in those units).
  fs::path Markers(const std::string& name, double scale, const Mat3& R, const std::string& units) const {
    io::MarkerTable t = io::ReadTrc(base_ / "data" / "markers.trc");
    for (Eigen::Index f = 0; f < t.xyz_m.rows(); ++f) {
      for (Eigen::Index k = 0; k + 2 < t.xyz_m.cols(); k += 3) {
        const Vec3 p = t.xyz_m.row(f).segment<3>(k).transpose();
        t.xyz_m.row(f).segment<3>(k) = (scale * R * p).transpose();
      }
    }
    const fs::path path = dir_ / name;
    io::WriteTrc(path, t, units);
    return path;
  }

};

Mat3 AboutX(double angle_rad) { return Eigen::AngleAxisd(angle_rad, Vec3::UnitX()).toRotationMatrix(); }

TEST_F(Mistakes, MetresLabelledMillimetresIsRefused) {
  // Numbers in metres, the header says mm: read as 1/1000 of the real size.
  const Outcome r = Ik(Markers("metres_as_mm.trc", 1e-3, Mat3::Identity(), "mm"));
  EXPECT_EXIT_CODE(r, kInput);
  EXPECT_THAT(r.output, HasSubstr("units look like metres"));
  EXPECT_THAT(r.output, HasSubstr("Units field"));
  EXPECT_FALSE(fs::exists(dir_ / "out1" / "summary.json"));
}

TEST_F(Mistakes, MillimetresLabelledMetresIsRefused) {
  const Outcome r = Ik(Markers("mm_as_metres.trc", 1e3, Mat3::Identity(), "m"));
  EXPECT_EXIT_CODE(r, kInput);
  EXPECT_THAT(r.output, HasSubstr("millimetres read as metres"));
  EXPECT_FALSE(fs::exists(dir_ / "out1" / "summary.json"));
}

TEST_F(Mistakes, CorrectUnitsPass) {
  // The same file, correctly labelled, in centimetres: no units complaint, status 0.
  const Outcome r = Ik(Markers("cm.trc", 1.0, Mat3::Identity(), "cm"));
  EXPECT_EXIT_CODE(r, 0);
  EXPECT_THAT(r.output, Not(HasSubstr("times as wide")));
  EXPECT_THAT(r.output, Not(HasSubstr("upside down")));
}

TEST_F(Mistakes, YUpDataWithoutDataFrameWarns) {
  // The world's z (up) becomes the file's y: what OpenSim's files hold.
  const Outcome r = Ik(Markers("y_up.trc", 1.0, AboutX(-M_PI / 2), "mm"));
  EXPECT_EXIT_CODE(r, kPoorFrames);
  EXPECT_THAT(r.output, HasSubstr("the subject lies along world +y"));
  EXPECT_THAT(r.output, HasSubstr("data_frame: {up: +y}"));
  const std::string summary = Slurp(dir_ / "out1" / "summary.json");
  EXPECT_THAT(summary, HasSubstr("the subject lies along world +y"));
}

TEST_F(Mistakes, UpsideDownDataWarns) {
  // What a z-down map does to z-up data: half a turn about x.
  const Outcome r = Ik(Markers("z_down.trc", 1.0, AboutX(M_PI), "mm"));
  EXPECT_EXIT_CODE(r, kPoorFrames);
  EXPECT_THAT(r.output, HasSubstr("the subject is upside down"));
  EXPECT_THAT(Slurp(dir_ / "out1" / "summary.json"), HasSubstr("upside down"));
}

TEST_F(Mistakes, ErrorsFarAboveTheNoiseWarn) {
  // 20 mm of noise against the 1 mm the solver expects.
  const Outcome s = RunKinefit({"synth", "--sensors", "v1-markers", "--rate", "25", "--noise-mm", "20", "-o",
                                (dir_ / "noisy").string()},
                               dir_ / "synth.log");
  ASSERT_EQ(s.code, 0) << s.output;
  const Outcome r = Ik(dir_ / "noisy");
  EXPECT_EXIT_CODE(r, kPoorFrames);
  EXPECT_THAT(r.output, HasSubstr("times the sensors' expected noise (σ = 1.0 mm)"));
  // Told the real noise, the same data are fine as far as this check goes.
  Spit(dir_ / "weights.yaml", "default: {position_sigma_mm: 20}\n");
  const Outcome w = Ik(dir_ / "noisy", {"--weights", (dir_ / "weights.yaml").string()});
  EXPECT_THAT(w.output, Not(HasSubstr("times the sensors' expected noise")));
}

TEST_F(Mistakes, EmptyColumnWarnsAsAnAbsentOne) {
  // LFoot2 absent from the data, and present but empty in every frame: one warning.
  const Outcome absent_synth = RunKinefit({"synth", "--sensors", "v1-markers", "--rate", "25", "--without", "LFoot2", "-o",
                                           (dir_ / "absent").string()},
                                          dir_ / "synth.log");
  ASSERT_EQ(absent_synth.code, 0) << absent_synth.output;
  io::MarkerTable t = io::ReadTrc(base_ / "data" / "markers.trc");
  const int k = t.MarkerIndex("LFoot2");
  ASSERT_GE(k, 0);
  t.xyz_m.middleCols(3 * k, 3).setConstant(std::numeric_limits<double>::quiet_NaN());
  io::WriteTrc(dir_ / "empty.trc", t, "mm");
  const std::string warning = "sensor 'LFoot2' has no data: treated as missing in every frame";
  const Outcome absent = Ik(dir_ / "absent", {"--allow-underdetermined"});
  EXPECT_THAT(absent.output, HasSubstr(warning));
  const Outcome empty = Ik(dir_ / "empty.trc", {"--allow-underdetermined"});
  EXPECT_THAT(empty.output, HasSubstr(warning));
  EXPECT_EQ(empty.code, absent.code) << empty.output;
  // --strict: the warning fails the run.
  const Outcome strict = Ik(dir_ / "empty.trc", {"--allow-underdetermined", "--strict"});
  EXPECT_EXIT_CODE(strict, kPoorFrames);
}

TEST_F(Mistakes, MissingPathSaysNoSuchFile) {
  const Outcome r = Ik(dir_ / "nowhere.trc");
  EXPECT_EXIT_CODE(r, kInput);
  EXPECT_THAT(r.output, HasSubstr("nowhere.trc: no such file or directory"));
  EXPECT_THAT(r.output, Not(HasSubstr("unknown measurement format")));
}

TEST_F(Mistakes, LabDirectoryListsItsFiles) {
  fs::create_directories(dir_ / "lab");
  fs::copy_file(base_ / "data" / "markers.trc", dir_ / "lab" / "walk1.trc");
  fs::copy_file(base_ / "data" / "markers.trc", dir_ / "lab" / "static.trc");
  const Outcome r = Ik(dir_ / "lab");
  EXPECT_EXIT_CODE(r, kInput);
  EXPECT_THAT(r.output, HasSubstr("not one written by 'kinefit synth'"));
  EXPECT_THAT(r.output, HasSubstr("lab files in it: static.trc, walk1.trc"));
}

}  // namespace
}  // namespace kinefit::faults
