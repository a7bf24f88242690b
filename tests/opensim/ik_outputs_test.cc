// IK outputs as OpenSim writes them: checked against OpenSim's own .mot in shared/ and
// against values computed by hand.
#include <gtest/gtest.h>

#include <numbers>

#include "kinefit/io/sto.h"
#include "kinefit/opensim/ik_outputs.h"
#include "test_util.h"

namespace kinefit::opensim {
namespace {

using kinefit::testing::SharedData;

const std::vector<OsimCoordinate> kCoordinates = {
    {"pelvis_tilt", "ground_pelvis", MotionType::kRotational},
    {"pelvis_tx", "ground_pelvis", MotionType::kTranslational},
    {"knee_angle_r_beta", "patellofemoral_r", MotionType::kCoupled},
};

TEST(IkOutputs, MotionFileHasOpenSimsHeaderAndDegreesForRotationsOnly) {
  const std::vector<double> t = {0.4, 0.5};
  Eigen::MatrixXd q(2, 3);
  q << std::numbers::pi / 2, 0.6, 0.25, -std::numbers::pi / 4, 0.7, 0.5;
  const std::string text = io::FormatSto(IkMotionTable(t, kCoordinates, q));
  // OpenSim's header lines, in its order (subject01_walk1_ik.mot).
  EXPECT_EQ(text.rfind("Coordinates\nversion=1\nnRows=2\nnColumns=4\ninDegrees=yes\n", 0), 0u) << text;
  EXPECT_NE(text.find("Units are S.I. units (second, meters, Newtons, ...)\nAngles are in degrees.\nendheader\n"
                      "time\tpelvis_tilt\tpelvis_tx\tknee_angle_r_beta\n"),
            std::string::npos)
      << text;
  const io::NumericTable back = io::ParseSto(text, "ik.mot");
  EXPECT_TRUE(back.in_degrees);
  EXPECT_EQ(back.name, "Coordinates");
  EXPECT_DOUBLE_EQ(back.values(0, 0), 90.0);
  EXPECT_DOUBLE_EQ(back.values(1, 0), -45.0);
  EXPECT_DOUBLE_EQ(back.values(0, 1), 0.6);  // metres stay metres
  EXPECT_DOUBLE_EQ(back.values(1, 2), 0.5);  // coupled coordinates are not converted
}

// The header of OpenSim's own IK result reads back the same through the same reader.
TEST(IkOutputs, MotionFileMatchesOpenSimsOwnFile) {
  const auto path = SharedData("gait/opensim-gait2354/subject01_walk1_ik.mot");
  KINEFIT_REQUIRE_SHARED(path);
  const io::NumericTable theirs = io::ReadSto(path);
  std::vector<OsimCoordinate> coords;
  for (const auto& label : theirs.labels) {
    const bool translation = label == "pelvis_tx" || label == "pelvis_ty" || label == "pelvis_tz";
    coords.push_back({label, "", translation ? MotionType::kTranslational : MotionType::kRotational});
  }
  Eigen::MatrixXd si = theirs.values;
  for (std::size_t c = 0; c < coords.size(); ++c) {
    if (coords[c].motion == MotionType::kRotational) si.col(static_cast<Eigen::Index>(c)) *= std::numbers::pi / 180;
  }
  const io::NumericTable ours = io::ParseSto(io::FormatSto(IkMotionTable(theirs.time_s, coords, si)), "ours.mot");
  EXPECT_EQ(ours.name, theirs.name);
  EXPECT_EQ(ours.in_degrees, theirs.in_degrees);
  EXPECT_EQ(ours.labels, theirs.labels);
  EXPECT_EQ(ours.comments, theirs.comments);
  EXPECT_EQ(ours.time_s, theirs.time_s);
  EXPECT_LT((ours.values - theirs.values).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(IkOutputs, MotionsReadBackToSiUnits) {
  const std::vector<double> t = {0.0};
  Eigen::MatrixXd q(1, 3);
  q << 0.3, 0.6, 0.25;
  const io::NumericTable table = io::ParseSto(io::FormatSto(IkMotionTable(t, kCoordinates, q)), "m.mot");
  const Eigen::MatrixXd back = MotionToSi(table, kCoordinates, "m.mot");
  EXPECT_LT((back - q).cwiseAbs().maxCoeff(), 1e-12);
  // Columns are found by name, in any order; a missing one is named.
  std::vector<OsimCoordinate> reordered = {kCoordinates[2], kCoordinates[0]};
  const Eigen::MatrixXd two = MotionToSi(table, reordered, "m.mot");
  EXPECT_DOUBLE_EQ(two(0, 0), 0.25);
  EXPECT_NEAR(two(0, 1), 0.3, 1e-12);
  reordered.push_back({"hip_flexion_r", "hip_r", MotionType::kRotational});
  EXPECT_TRUE(kinefit::testing::ThrowsInputError([&] { MotionToSi(table, reordered, "m.mot"); },
                                                 {"m.mot:", "hip_flexion_r"}));
}

TEST(IkOutputs, MarkerErrorsAreTotalRmsAndMax) {
  const std::vector<double> t = {0.0, 0.1};
  Eigen::MatrixXd sq(2, 2);
  sq << 9e-4, 16e-4,  // 3 cm and 4 cm
      0.0, 1e-4;
  const io::NumericTable e = IkMarkerErrorsTable(t, sq);
  EXPECT_EQ(e.name, "Model Marker Errors from IK");
  EXPECT_FALSE(e.in_degrees);
  EXPECT_EQ(e.labels, (std::vector<std::string>{"total_squared_error", "marker_error_RMS", "marker_error_max"}));
  EXPECT_DOUBLE_EQ(e.values(0, 0), 25e-4);
  EXPECT_DOUBLE_EQ(e.values(0, 1), std::sqrt(12.5e-4));
  EXPECT_DOUBLE_EQ(e.values(0, 2), 0.04);
  EXPECT_DOUBLE_EQ(e.values(1, 2), 0.01);
  const std::string text = io::FormatSto(e);
  EXPECT_EQ(text.rfind("Model Marker Errors from IK\nversion=1\nnRows=2\nnColumns=4\ninDegrees=no\nendheader\n"
                       "time\ttotal_squared_error\tmarker_error_RMS\tmarker_error_max\n",
                       0),
            0u)
      << text;
  EXPECT_EQ(IkMarkerErrorsFileName("subject01"), "subject01_ik_marker_errors.sto");
}

TEST(IkOutputs, MarkerLocationsHaveTxTyTzColumns) {
  const std::vector<double> t = {0.0};
  Eigen::MatrixXd loc(1, 6);
  loc << 1, 2, 3, 4, 5, 6;
  const io::NumericTable l = IkMarkerLocationsTable(t, {"A", "B"}, loc);
  EXPECT_EQ(l.name, "Model Marker Locations from IK");
  EXPECT_EQ(l.labels, (std::vector<std::string>{"A_tx", "A_ty", "A_tz", "B_tx", "B_ty", "B_tz"}));
  EXPECT_EQ(l.values(0, 4), 5.0);
  EXPECT_EQ(IkMarkerLocationsFileName("s"), "s_ik_model_marker_locations.sto");
  EXPECT_TRUE(kinefit::testing::ThrowsInputError([&] { IkMarkerLocationsTable(t, {"A"}, loc); }, {"1x6", "1x3"}));
}

}  // namespace
}  // namespace kinefit::opensim
