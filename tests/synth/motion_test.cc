#include "kinefit/synth/motion.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/model/model_file.h"

namespace kinefit {
namespace {

TEST(Motion, MotFileRoundTripAndResampling) {
  const Model model = LoadModel("lower-limb");
  const MotionCurves c = SampleBuiltinMotion("sit-down", model, 100.0);
  const auto path = std::filesystem::temp_directory_path() / "kinefit_motion_rt.mot";
  io::WriteSto(path, ToMotTable(c, "rt"));
  const MotionCurves back = ReadMotion(path, model);
  EXPECT_LT((back.values - c.values).cwiseAbs().maxCoeff(), 1e-12);
  // Resampled at 50 Hz from 100 Hz: every other row.
  const MotionCurves half = LoadMotion(path.string(), model, 50.0);
  ASSERT_EQ(half.time_s.size(), 301u);
  EXPECT_LT((half.values.row(100) - c.values.row(200)).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Motion, UnknownColumnIsAnError) {
  const auto path = std::filesystem::temp_directory_path() / "kinefit_motion_bad.mot";
  WriteFileAtomic(path, "bad\nversion=1\ninDegrees=yes\nendheader\ntime\tLHip_1\tLHipp_2\n0\t1\t2\n0.1\t1\t2\n");
  const Model model = LoadModel("lower-limb");
  try {
    ReadMotion(path, model);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("'LHipp_2' is not a coordinate"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("did you mean LHip_2"));
  }
}

TEST(Motion, StateRowRoundTrip) {
  const Model model = LoadModel("lower-limb");
  const MotionCurves c = SampleBuiltinMotion("sit-down", model, 10.0);
  for (std::size_t f = 0; f < c.time_s.size(); ++f) {
    const Eigen::VectorXd row = CurvesRowFromState(model, StateFromCurves(model, c, f));
    EXPECT_LT((row.transpose() - c.values.row(static_cast<Eigen::Index>(f))).cwiseAbs().maxCoeff(), 1e-12);
  }
}

}  // namespace
}  // namespace kinefit
