#include "kinefit/io/opensense.h"

#include <gtest/gtest.h>

#include <cmath>

#include "io/io_test_util.h"

namespace kinefit::io {
namespace {

using testing::ScratchDir;
using testing::SharedData;
using testing::ThrowsInputError;

// Quaternion components are written with 15 significant digits.
constexpr double kRoundTripAbs = 1e-13;
// The shared files print 16 digits; renormalising moves them by ~1e-16 relative.
constexpr double kParsedAbs = 1e-12;

bool ContainsWarning(const OrientationTable& t, std::string_view fragment) {
  for (const auto& w : t.warnings) {
    if (w.find(fragment) != std::string::npos) return true;
  }
  return false;
}

const std::string kHeader = "DataRate=100.000000\nDataType=Quaternion\nversion=3\nOpenSimVersion=4.1\nendheader\n";

TEST(OpenSense, RoundTrip) {
  OrientationTable in;
  in.rate_hz = 100;
  in.labels = {"pelvis_imu", "femur_r_imu"};
  for (int f = 0; f < 5; ++f) {
    in.time_s.push_back(f * 0.01);
    for (int k = 0; k < 2; ++k) {
      in.q.push_back(Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * f + k, Eigen::Vector3d(1, 2 - k, 3).normalized())));
    }
  }
  const auto path = ScratchDir() / "orientations.sto";
  WriteOpenSenseQuaternions(path, in);
  const OrientationTable out = ReadOpenSenseQuaternions(path);
  EXPECT_EQ(out.rate_hz, 100);
  EXPECT_EQ(out.labels, in.labels);
  EXPECT_TRUE(out.warnings.empty()) << out.warnings.front();
  ASSERT_EQ(out.q.size(), in.q.size());
  for (std::size_t i = 0; i < in.q.size(); ++i) {
    EXPECT_NEAR((out.q[i].coeffs() - in.q[i].coeffs()).norm(), 0.0, kRoundTripAbs) << i;
  }
  EXPECT_EQ(out.Column("femur_r_imu"), 1);
  EXPECT_EQ(out.at(3, 1).coeffs(), out.q[3 * 2 + 1].coeffs());
}

TEST(OpenSense, RenormalisesAndWarnsOnlyWhenFarOff) {
  const OrientationTable t =
      ParseOpenSenseQuaternions(kHeader + "time\ta\tb\n0\t2,0,0,0\t0.99995,0,0,0\n", "norm.sto");
  EXPECT_DOUBLE_EQ(t.at(0, 0).w(), 1.0);
  EXPECT_DOUBLE_EQ(t.at(0, 1).w(), 1.0);
  EXPECT_TRUE(ContainsWarning(t, "renormalised 1 quaternion"));
}

TEST(OpenSense, BadCellsNameLineAndColumn) {
  EXPECT_TRUE(ThrowsInputError(
      [] { ParseOpenSenseQuaternions(kHeader + "time\ta\tb\n0\t1,0,0,0\tnan,0,0,0\n", "nan.sto"); },
      {"nan.sto:7:", "non-finite", "'b'"}));
  EXPECT_TRUE(ThrowsInputError(
      [] { ParseOpenSenseQuaternions(kHeader + "time\ta\tb\n0\t1,0,0,0\t1,0,0,0\n0.01\t0,0,0,0\t1,0,0,0\n", "z.sto"); },
      {"z.sto:8:", "zero-norm", "'a'"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseOpenSenseQuaternions(kHeader + "time\ta\n0\t1,0,0\n", "three.sto"); },
                               {"three.sto:7:", "'1,0,0'", "'a'", "w,x,y,z"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseOpenSenseQuaternions(kHeader + "time\ta\n0\t1,0,x,0\n", "x.sto"); },
                               {"x.sto:7:", "'1,0,x,0'"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseOpenSenseQuaternions(kHeader + "time\ta\tb\n0\t1,0,0,0\n", "cols.sto"); },
                               {"cols.sto:7:", "expected 3", "got 2"}));
  EXPECT_TRUE(ThrowsInputError(
      [] { ParseOpenSenseQuaternions(kHeader + "time\ta\n0.1\t1,0,0,0\n0.1\t1,0,0,0\n", "time.sto"); },
      {"time.sto:8:", "non-monotonic"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseOpenSenseQuaternions("DataRate=100\ntime\ta\n", "noend.sto"); },
                               {"noend.sto:2:", "endheader"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseOpenSenseQuaternions(kHeader + "t\ta\n", "notime.sto"); },
                               {"notime.sto:6:", "'time'"}));
}

TEST(OpenSense, WriterRefusesBadTables) {
  OrientationTable t;
  t.rate_hz = 50;
  t.labels = {"a"};
  t.time_s = {0, 1};
  t.q = {Eigen::Quaterniond::Identity()};
  EXPECT_TRUE(ThrowsInputError([&] { FormatOpenSenseQuaternions(t); }, {"1 quaternions", "2 frames"}));
  t.q.push_back(Eigen::Quaterniond(0, 0, 0, 0));
  EXPECT_TRUE(ThrowsInputError([&] { FormatOpenSenseQuaternions(t); }, {"frame 1", "'a'"}));
}

TEST(OpenSenseSharedData, WalkingOrientations) {
  const auto path = SharedData("imu/opensense/walking_orientations.sto");
  KINEFIT_REQUIRE_SHARED(path);
  const OrientationTable t = ReadOpenSenseQuaternions(path);
  EXPECT_EQ(t.rate_hz, 100);
  EXPECT_EQ(t.labels, (std::vector<std::string>{"torso_imu", "pelvis_imu", "tibia_r_imu", "femur_r_imu",
                                                "tibia_l_imu", "femur_l_imu", "calcn_r_imu", "calcn_l_imu"}));
  ASSERT_GT(t.time_s.size(), 1700u);  // ~17+ s at 100 Hz (the IK setup uses 10.5-17 s)
  EXPECT_DOUBLE_EQ(t.time_s[1], 0.01);
  EXPECT_GE(t.time_s.back(), 17.0);
  EXPECT_NEAR(t.at(0, 0).w(), 0.5105588968224414, kParsedAbs);
  EXPECT_NEAR(t.at(0, 0).z(), 0.2882240976375608, kParsedAbs);
  EXPECT_NEAR(t.at(1, 1).x(), 0.457135138781755, kParsedAbs);
  EXPECT_TRUE(t.warnings.empty()) << t.warnings.front();
}

TEST(OpenSenseSharedData, PlacementOrientations) {
  const auto path = SharedData("imu/opensense/placement_orientations.sto");
  KINEFIT_REQUIRE_SHARED(path);
  const OrientationTable t = ReadOpenSenseQuaternions(path);
  EXPECT_EQ(t.time_s.size(), 1u);
  EXPECT_EQ(t.labels.size(), 8u);
  EXPECT_NEAR(t.at(0, 7).y(), 0.9512424323165625, kParsedAbs);
  const OrientationTable back = ParseOpenSenseQuaternions(FormatOpenSenseQuaternions(t), "again.sto");
  for (std::size_t i = 0; i < t.q.size(); ++i) {
    EXPECT_NEAR((back.q[i].coeffs() - t.q[i].coeffs()).norm(), 0.0, kRoundTripAbs);
  }
}

}  // namespace
}  // namespace kinefit::io
