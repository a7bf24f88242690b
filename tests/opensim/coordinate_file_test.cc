// from_file coordinate tasks: the natural quintic spline OpenSim's GCVSpline (degree 5,
// error variance 0) interpolates with, and the tasks' per-frame targets in the IK tool.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include "kinefit/common/error.h"
#include "kinefit/io/sto.h"
#include "kinefit/opensim/coordinate_file.h"
#include "kinefit/opensim/ik_outputs.h"
#include "kinefit/opensim/ik_tool.h"
#include "test_util.h"

namespace kinefit::opensim {
namespace {

using kinefit::testing::SharedData;

std::vector<double> UnevenKnots(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> step(0.2, 1.5);
  std::vector<double> x{-1.0};
  for (int i = 1; i < n; ++i) x.push_back(x.back() + step(rng));
  return x;
}

// An independent construction of the same interpolant: in 1-D the natural spline of
// degree 5 is s(x) = Σ c_i |x − x_i|⁵ + a + b x + c x² with Σ c_i x_i^k = 0 (k = 0, 1, 2).
double PolyharmonicInterpolant(const std::vector<double>& x, const std::vector<double>& y, double at) {
  const int n = static_cast<int>(x.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n + 3, n + 3);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n + 3);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) A(i, j) = std::pow(std::abs(x[i] - x[j]), 5);
    for (int k = 0; k < 3; ++k) A(i, n + k) = A(n + k, i) = std::pow(x[i], k);
    b[i] = y[i];
  }
  const Eigen::VectorXd c = A.fullPivLu().solve(b);
  double s = c[n] + c[n + 1] * at + c[n + 2] * at * at;
  for (int i = 0; i < n; ++i) s += c[i] * std::pow(std::abs(at - x[i]), 5);
  return s;
}

TEST(NaturalQuinticSpline, ReproducesQuadraticsEverywhere) {
  const std::vector<double> x = UnevenKnots(9, 3);
  std::vector<double> y;
  for (double v : x) y.push_back(0.3 - 1.7 * v + 0.45 * v * v);
  const NaturalQuinticSpline s(x, y);
  for (double at = x.front() - 2.0; at < x.back() + 2.0; at += 0.0731) {
    EXPECT_NEAR(s.Value(at), 0.3 - 1.7 * at + 0.45 * at * at, 1e-10) << at;
    EXPECT_NEAR(s.Derivative(at, 1), -1.7 + 0.9 * at, 1e-9) << at;
  }
}

TEST(NaturalQuinticSpline, MatchesAnIndependentConstruction) {
  const std::vector<double> x = UnevenKnots(12, 7);
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<double> y;
  for (std::size_t i = 0; i < x.size(); ++i) y.push_back(noise(rng));
  const NaturalQuinticSpline s(x, y);
  for (std::size_t i = 0; i < x.size(); ++i) EXPECT_NEAR(s.Value(x[i]), y[i], 1e-12);
  for (double at = x.front() - 1.0; at < x.back() + 1.0; at += 0.0917) {
    EXPECT_NEAR(s.Value(at), PolyharmonicInterpolant(x, y, at), 1e-8) << at;
  }
  // C⁴ at interior knots, f''' = f'''' = 0 at the ends.
  for (std::size_t i = 1; i + 1 < x.size(); ++i) {
    for (int j = 1; j <= 4; ++j) {
      const double left = s.Derivative(x[i] - 1e-9, j), right = s.Derivative(x[i] + 1e-9, j);
      EXPECT_NEAR(left, right, 1e-5 * (1.0 + std::abs(left))) << "knot " << i << " derivative " << j;
    }
  }
  for (int j = 3; j <= 4; ++j) {
    EXPECT_NEAR(s.Derivative(x.front(), j), 0.0, 1e-8);
    EXPECT_NEAR(s.Derivative(x.back(), j), 0.0, 1e-8);
  }
}

TEST(NaturalQuinticSpline, RefusesTooFewOrUnorderedKnots) {
  EXPECT_THROW(NaturalQuinticSpline({0.0, 1.0}, {1.0, 2.0}), std::invalid_argument);
  EXPECT_THROW(NaturalQuinticSpline({0.0, 1.0, 1.0}, {1.0, 2.0, 3.0}), std::invalid_argument);
}

IkSetup WalkSetupWithKneeFromFile(double weight) {
  IkSetup setup = ReadIkSetup(SharedData("gait/opensim-gait2354/subject01_Setup_IK.xml").string());
  setup.coordinate_file = SharedData("gait/opensim-gait2354/subject01_walk1_ik.mot");
  IkCoordinateTask knee;
  knee.name = "knee_angle_r";
  knee.weight = weight;
  knee.value_type = CoordinateValueType::kFromFile;
  setup.coordinate_tasks.push_back(knee);
  return setup;
}

// A heavily weighted from_file task holds its coordinate on the file's values (OpenSim's
// own solution, whose rows are at the marker frames' times); the objective counts it.
TEST(IkToolFromFile, HeavyTaskFollowsTheCoordinateFile) {
  KINEFIT_REQUIRE_SHARED(SharedData("gait/opensim-gait2354"));
  const IkProblem p = BuildIkProblem(WalkSetupWithKneeFromFile(1e8), {});
  const IkToolResult r = SolveIkProblem(p);
  const io::NumericTable mot = io::ReadSto(SharedData("gait/opensim-gait2354/subject01_walk1_ik.mot"));
  const int column = mot.Column("knee_angle_r");
  ASSERT_GE(column, 0);
  const int knee = p.model.FindCoordinate("knee_angle_r");
  double worst_deg = 0.0;
  for (std::size_t f = 0; f < r.states.size(); ++f) {
    std::size_t row = 0;
    while (row < mot.time_s.size() && std::abs(mot.time_s[row] - p.data.time_s[f]) > 1e-6) ++row;
    ASSERT_LT(row, mot.time_s.size());
    const double ours_deg = CoordinateValue(p.model, r.states[f], knee) * 180.0 / M_PI;
    worst_deg = std::max(worst_deg, std::abs(ours_deg - mot.values(static_cast<Eigen::Index>(row), column)));
  }
  // Marker forces of ~0.1 m² per rad against a weight of 1e8 move it by ~1e-9 rad; the
  // .mot's values carry 8 decimals.
  EXPECT_LT(worst_deg, 1e-5);
  EXPECT_EQ(r.not_converged, 0);
}

TEST(IkToolFromFile, MissingColumnNamesTheFileAndTheCoordinate) {
  KINEFIT_REQUIRE_SHARED(SharedData("gait/opensim-gait2354"));
  IkSetup setup = WalkSetupWithKneeFromFile(1.0);
  setup.coordinate_file = kinefit::testing::ScratchDir() / "left_knee_only.mot";
  std::ofstream(setup.coordinate_file) << "Coordinates\nversion=1\nnRows=3\nnColumns=2\ninDegrees=yes\nendheader\n"
                                          "time\tknee_angle_l\n0.4\t1\n0.5\t2\n0.6\t3\n";
  EXPECT_TRUE(kinefit::testing::ThrowsInputError([&] { BuildIkProblem(setup, {}); },
                                                 {"left_knee_only.mot", "no column for coordinate 'knee_angle_r'"}));
}

}  // namespace
}  // namespace kinefit::opensim
