// Frame selection on exercises without a still start (issue 13, defect 3): the noise
// threshold must not come from a moving reference interval, and the messages must
// agree with their own numbers.
#include <gtest/gtest.h>

#include "calib_test_util.h"
#include "kinefit/common/error.h"

namespace kinefit::test {
namespace {

// The hip exercise from its first second on: it moves from the first frame.
VirtualSession MovingFromTheStart(const Model& truth) {
  SynthOptions so;
  so.noise_position_m = 1e-3;
  VirtualSession v = Record(truth, std::vector<std::string>{"calib-hips"}, so);
  v.exercises[0] = KeepFrames(v.exercises[0], [](std::size_t f) { return f >= 60; });
  return v;
}

TEST(FrameSelection, ExerciseWithoutStillStartStillLocatesTheHips) {
  const Model truth = Subject("v3-clusters");
  const VirtualSession v = MovingFromTheStart(truth);
  CalibrationOptions o;
  o.unmoved_joint = UnmovedJointPolicy::kKeepGeneric;  // knees and ankles do not move
  o.refine = false;
  const CalibrationResult r = Calibrate(Generic("v3-clusters"), v.exercises, o);
  SCOPED_TRACE(FormatCalibrationTable(r));
  for (const char* hip : {"LHip", "RHip"}) {
    const JointCalibration& c = r.joints[r.model.FindJoint(hip)];
    EXPECT_EQ(c.verdict, JointVerdict::kOk) << hip << ": " << c.message;
    EXPECT_GT(c.frames_used, 60) << hip;  // with the moving interval's noise raising the threshold: 7
  }
  bool warned = false;
  for (const std::string& w : r.warnings) warned = warned || w.find("not still during the reference interval") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(FrameSelection, MessageDoesNotContradictItsNumbers) {
  // A joint that rotated a lot but kept few frames (a very coarse threshold) is not told
  // to "rotate more".
  const Model truth = Subject("v3-clusters");
  const VirtualSession v = Record(truth, std::vector<std::string>{"calib-hips"}, {});
  CalibrationOptions o;
  o.min_rotation_change_deg = 80.0;
  o.refine = false;
  try {
    (void)Calibrate(Generic("v3-clusters"), v.exercises, o);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("LHip"), std::string::npos) << msg;
    EXPECT_NE(msg.find("informative"), std::string::npos) << msg;
    EXPECT_NE(msg.find("lower the threshold"), std::string::npos) << msg;
  }
}

}  // namespace
}  // namespace kinefit::test
