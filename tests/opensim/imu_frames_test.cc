// The model OpenSense's IMU placer writes, read back by the reader: new IMU frames at the
// body's mass centre with the given rotation, existing ones re-oriented in place.
#include <gtest/gtest.h>

#include "kinefit/common/files.h"
#include "kinefit/math/so3.h"
#include "kinefit/opensim/imu_frames.h"
#include "kinefit/opensim/osim_model.h"
#include "test_util.h"

namespace kinefit::opensim {
namespace {

using kinefit::testing::SharedData;
using kinefit::testing::ThrowsInputError;

TEST(ImuFrames, PlacedFramesReadBackOnTheirBodies) {
  const auto path = SharedData("imu/opensense/Rajagopal2015_opensense.osim");
  KINEFIT_REQUIRE_SHARED(path);
  const std::string text = ReadFile(path);
  const Mat3 R1 = MatrixFromBryant123(Vec3(0.3, -1.2, 2.0));
  const Mat3 R2 = MatrixFromBryant123(Vec3(-0.5, 0.1, 0.7));
  const std::string placed = PlaceImuFrames(text, "r.osim", {{"pelvis_imu", R1}, {"tibia_r_imu", R2}});
  const OsimModel m = ParseOsim(placed, "placed.osim");
  ASSERT_TRUE(m.FindFrame("pelvis_imu"));
  EXPECT_EQ(m.FindFrame("pelvis_imu")->body, "pelvis");
  EXPECT_EQ(m.FindFrame("pelvis_imu")->path, "/bodyset/pelvis/pelvis_imu");
  EXPECT_LT((m.FindFrame("pelvis_imu")->X_body_frame.R - R1).cwiseAbs().maxCoeff(), 1e-14);
  // The bodies' mass_center in the file: pelvis (-0.0806358 0 0), tibia_r (0 -0.204691 0).
  EXPECT_EQ(m.FindFrame("pelvis_imu")->X_body_frame.p, Vec3(-0.080635799999999994, 0, 0));
  EXPECT_EQ(m.FindFrame("tibia_r_imu")->X_body_frame.p, Vec3(0, -0.20469100000000001, 0));
  EXPECT_LT((m.FindFrame("tibia_r_imu")->X_body_frame.R - R2).cwiseAbs().maxCoeff(), 1e-14);
  // The rest of the model is unchanged.
  const OsimModel original = ParseOsim(text, "r.osim");
  EXPECT_EQ(m.spec.joints.size(), original.spec.joints.size());
  EXPECT_EQ(m.frames.size(), original.frames.size() + 2);
  EXPECT_NE(placed.find("<!--"), std::string::npos);  // comments kept

  // Placing again re-orients the existing frame and keeps its translation.
  const std::string again = PlaceImuFrames(placed, "placed.osim", {{"pelvis_imu", R2}});
  const OsimModel m2 = ParseOsim(again, "again.osim");
  EXPECT_EQ(m2.frames.size(), m.frames.size());
  EXPECT_LT((m2.FindFrame("pelvis_imu")->X_body_frame.R - R2).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_EQ(m2.FindFrame("pelvis_imu")->X_body_frame.p, Vec3(-0.080635799999999994, 0, 0));
}

TEST(ImuFrames, UnknownBodiesAndNamesAreErrors) {
  const std::string model =
      "<OpenSimDocument Version=\"40000\">\n<Model name=\"m\">\n<Ground name=\"ground\"/>\n"
      "<BodySet name=\"bodyset\"><objects><Body name=\"a\"><mass_center>0 1 0</mass_center></Body></objects>"
      "</BodySet>\n<JointSet name=\"jointset\"><objects><WeldJoint name=\"w\"><socket_parent_frame>/ground"
      "</socket_parent_frame><socket_child_frame>/bodyset/a</socket_child_frame></WeldJoint></objects></JointSet>\n"
      "</Model>\n</OpenSimDocument>\n";
  EXPECT_TRUE(ThrowsInputError([&] { PlaceImuFrames(model, "m.osim", {{"b_imu", Mat3::Identity()}}); },
                               {"m.osim:4:", "no body 'b'"}));
  EXPECT_TRUE(ThrowsInputError([&] { PlaceImuFrames(model, "m.osim", {{"sensor3", Mat3::Identity()}}); },
                               {"m.osim:", "_imu"}));
  const std::string placed = PlaceImuFrames(model, "m.osim", {{"a_imu", Mat3::Identity()}});
  EXPECT_EQ(ParseOsim(placed, "p.osim").FindFrame("a_imu")->X_body_frame.p, Vec3(0, 1, 0));
}

}  // namespace
}  // namespace kinefit::opensim
