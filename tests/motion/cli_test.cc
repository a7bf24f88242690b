// `kinefit convert` and `kinefit ik --data LAB_FILE --map MAP`, through the built binary.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "kinefit/common/files.h"
#include "kinefit/math/so3.h"
#include "kinefit/model/model_file.h"
#include "kinefit/motion/lab_files.h"
#include "run_kinefit.h"
#include "test_util.h"

namespace kinefit {
namespace {

using ::testing::HasSubstr;
using testing::Quoted;
using testing::RunKinefit;
using testing::ScratchDir;

constexpr double kFloatTolerance_m = 2e-7;  // C3D's float mm, points within 2 m

Measurements Virtual() {
  Measurements m;
  m.sensor_names = {"LASI", "RASI", "Thigh"};
  m.kinds = {SensorKind::kPosition, SensorKind::kPosition, SensorKind::kCombined};
  for (int f = 0; f < 20; ++f) {
    m.time_s.push_back(f / 50.0);
    for (int s = 0; s < 3; ++s) {
      Sample x;
      x.p_world = Vec3(0.1 * s + 0.0123456 * f, 1.0 - 0.01 * s, 0.9 + std::sin(0.3 * f) / 7.0);
      x.R_world = ExpSO3(Vec3(0.05 * f, 0.1, -0.2 * s));
      x.quality = (s == 0 && f >= 5 && f < 8) ? 0.0 : 1.0;
      if (!x.valid()) x.p_world.setZero();
      m.samples.push_back(x);
    }
  }
  return m;
}

TEST(ConvertCli, MeasurementsToTrcAndC3dAndBack) {
  const auto dir = ScratchDir();
  const Measurements m = Virtual();
  WriteMeasurements(dir / "virtual.tsv", m);
  const auto to_c3d = RunKinefit("convert " + Quoted(dir / "virtual.tsv") + " " + Quoted(dir / "virtual.c3d"));
  ASSERT_EQ(to_c3d.exit_code, 0) << to_c3d.output;
  EXPECT_THAT(to_c3d.output, HasSubstr("kinefit measurements -> c3d: 20 of 20 frames, 3 sensors"));
  EXPECT_THAT(to_c3d.output, HasSubstr("lose their orientation"));  // Thigh's orientation
  const auto back = RunKinefit("convert " + Quoted(dir / "virtual.c3d") + " " + Quoted(dir / "back.tsv"));
  ASSERT_EQ(back.exit_code, 0) << back.output;
  const Measurements b = ReadMeasurements(dir / "back.tsv");
  ASSERT_EQ(b.sensor_names, m.sensor_names);
  ASSERT_EQ(b.num_frames(), m.num_frames());
  for (std::size_t f = 0; f < m.num_frames(); ++f) {
    EXPECT_NEAR(b.time_s[f], m.time_s[f], 1e-12);
    for (std::size_t s = 0; s < 3; ++s) {
      EXPECT_EQ(b.at(f, s).quality, m.at(f, s).quality);
      EXPECT_LT((b.at(f, s).p_world - m.at(f, s).p_world).norm(), kFloatTolerance_m) << f << " " << s;
    }
  }
  const auto trc = RunKinefit("convert --every 4 " + Quoted(dir / "virtual.tsv") + " " + Quoted(dir / "virtual.trc"));
  ASSERT_EQ(trc.exit_code, 0) << trc.output;
  const io::MarkerTable t = io::ReadTrc(dir / "virtual.trc");
  EXPECT_EQ(t.num_frames(), 6);  // 0, 4, 8, 12, 16 and the last, 19
  EXPECT_NEAR(t.time_s.back(), 19 / 50.0, 1e-12);
  EXPECT_TRUE(t.xyz_m.allFinite());  // LASI's dropout (frames 5-7) is not among them
}

TEST(ConvertCli, UnsupportedPairsFailWithoutOutput) {
  const auto dir = ScratchDir();
  WriteMeasurements(dir / "virtual.tsv", Virtual());
  const auto mot = RunKinefit("convert " + Quoted(dir / "virtual.tsv") + " " + Quoted(dir / "out.mot"));
  EXPECT_EQ(mot.exit_code, 1);
  EXPECT_THAT(mot.output, HasSubstr("kinefit: error: convert: cannot write"));
  EXPECT_THAT(mot.output, HasSubstr("joint angles (.mot) come from 'kinefit ik'"));
  // A missing file says so; an existing one of an unknown kind names its extension.
  const auto missing = RunKinefit("convert " + Quoted(dir / "virtual.tsv") + ".xyz " + Quoted(dir / "out.trc"));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_THAT(missing.output, HasSubstr("virtual.tsv.xyz: no such file or directory"));
  std::filesystem::copy_file(dir / "virtual.tsv", dir / "virtual.tsv.xyz");
  const auto in = RunKinefit("convert " + Quoted(dir / "virtual.tsv") + ".xyz " + Quoted(dir / "out.trc"));
  EXPECT_EQ(in.exit_code, 1);
  EXPECT_THAT(in.output, HasSubstr("unknown measurement format '.xyz'"));
  const auto map = RunKinefit("convert --map plugin-gait " + Quoted(dir / "virtual.tsv") + " " + Quoted(dir / "out.trc"));
  EXPECT_EQ(map.exit_code, 1);
  EXPECT_THAT(map.output, HasSubstr("builtin:plugin-gait"));
  EXPECT_THAT(map.output, HasSubstr("label 'LTHI' is not in the data"));
  const auto every = RunKinefit("convert --every 0 " + Quoted(dir / "virtual.tsv") + " " + Quoted(dir / "out.trc"));
  EXPECT_EQ(every.exit_code, 1);
  EXPECT_FALSE(std::filesystem::exists(dir / "out.mot"));
  EXPECT_FALSE(std::filesystem::exists(dir / "out.trc"));
}

TEST(ConvertCli, C3dToTrcWithAMapRenamesAndTurns) {
  const auto path = testing::SharedData("gait/pycgm-plugin-gait/Movement_trial.c3d");
  KINEFIT_REQUIRE_SHARED(path);
  const auto dir = ScratchDir();
  const auto r = RunKinefit("convert --map plugin-gait --every 2 " + Quoted(path) + " " + Quoted(dir / "pig.trc"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const io::MarkerTable t = io::ReadTrc(dir / "pig.trc");
  EXPECT_EQ(t.num_markers(), 16);
  EXPECT_EQ(t.num_frames(), 162);  // 323 frames: 0, 2, ..., 322
  EXPECT_EQ(t.data_rate_hz, 60);
}

TEST(IkCli, LabFileWithoutAMapNamesTheFix) {
  const auto path = testing::SharedData("gait/opensim-gait2354/subject01_walk1.trc");
  KINEFIT_REQUIRE_SHARED(path);
  const auto r = RunKinefit("ik --data " + Quoted(path) + " -o " + Quoted(ScratchDir()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--map"));
}

// The end-to-end smoke of issue 6: a real walk, the built-in map, the generic model with
// sensors placed from the first frame (a first approximation, not calibration).
TEST(IkCli, Gait2354WalkRunsThroughWithTheBuiltinMap) {
  const auto path = testing::SharedData("gait/opensim-gait2354/subject01_walk1.trc");
  KINEFIT_REQUIRE_SHARED(path);
  const auto dir = ScratchDir();
  const auto r = RunKinefit("ik --data " + Quoted(path) + " --map gait2354 -o " + Quoted(dir));
  EXPECT_THAT(r.output, HasSubstr("placed 27 sensors of map builtin:gait2354 from frame 0"));
  const auto summary = nlohmann::json::parse(ReadFile(dir / "summary.json"));
  EXPECT_EQ(summary["frames"].get<int>(), 151);
  EXPECT_EQ(summary["failed_frames"].get<int>(), 0);
  // Sensors placed from one frame on a generic model: a frame or two miss the 5 cm
  // criterion, are flagged poor, and the exit status says so (4).
  EXPECT_LE(summary["poor_frames"].get<int>(), 3);
  ASSERT_EQ(r.exit_code, summary["poor_frames"].get<int>() > 0 ? 4 : 0) << r.output;
  ASSERT_EQ(summary["sensors"].size(), 27u);
  double worst_mean_m = 0.0;
  for (const auto& [name, s] : summary["sensors"].items()) worst_mean_m = std::max(worst_mean_m, s["mean_error_m"].get<double>());
  // The generic model's segment lengths are not the subject's: centimetres, not decimetres.
  EXPECT_LT(worst_mean_m, 0.04);
  // The model it used, with the placements, is written beside the results and loads back.
  const Model used = LoadModel((dir / "model.yaml").string());
  EXPECT_EQ(used.sensors().size(), 27u);
}

}  // namespace
}  // namespace kinefit
