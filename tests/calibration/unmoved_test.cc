// A joint that does not move cannot be located (thesis 6.3: three singular values ≈ 0).
#include <gtest/gtest.h>

#include "calib_test_util.h"
#include "kinefit/common/error.h"

namespace kinefit::test {
namespace {

TEST(Unmoved, JointsThatDidNotRotateAreAnInputErrorNamingThem) {
  const Model truth = Subject("v2-combined");
  const VirtualSession v = Record(truth, std::vector<std::string>{"calib-hips"}, {});
  try {
    (void)Calibrate(Generic("v2-combined"), v.exercises);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("too little rotation to locate the centre of 4 joint(s)"), std::string::npos) << msg;
    for (const char* joint : {"LKnee (LThigh–LLowerLeg)", "RKnee", "LAnkle", "RAnkle"}) {
      EXPECT_NE(msg.find(joint), std::string::npos) << joint << " in: " << msg;
    }
    EXPECT_NE(msg.find("range of motion seen 0.0°, 0.0°, 0.0° about axes 1, 2, 3"), std::string::npos) << msg;
    EXPECT_NE(msg.find("record a larger motion of this joint"), std::string::npos) << msg;
    EXPECT_NE(msg.find("A centre needs rotation through >= 30° about at least two axes"), std::string::npos) << msg;
    EXPECT_EQ(msg.find("LHip ("), std::string::npos) << "the hips moved: " << msg;
  }
}

TEST(Unmoved, KeepGenericReportsThemAndCalibratesTheRest) {
  const Model truth = Subject("v2-combined");
  const VirtualSession v = Record(truth, std::vector<std::string>{"calib-hips"}, {});
  CalibrationOptions o;
  o.unmoved_joint = UnmovedJointPolicy::kKeepGeneric;
  const CalibrationResult r = Calibrate(Generic("v2-combined"), v.exercises, o);
  SCOPED_TRACE(FormatCalibrationTable(r));
  const Model generic = Generic("v2-combined");
  for (const JointCalibration& c : r.joints) {
    const bool hip = c.name.find("Hip") != std::string::npos;
    EXPECT_EQ(c.verdict, hip ? JointVerdict::kOk : JointVerdict::kTooLittleRotation) << c.name;
    if (hip) {
      EXPECT_LT((c.c_world_reference - v.centres_reference[r.model.FindJoint(c.name)]).norm(), 1e-6) << c.name;
    } else {
      // The generic centre, in the subject's parent frame.
      EXPECT_LT((c.c_parent - generic.joints()[generic.FindJoint(c.name)].X_parent_jointP.p).norm(), 1e-12) << c.name;
    }
  }
  EXPECT_FALSE(r.warnings.empty());
}

}  // namespace
}  // namespace kinefit::test
