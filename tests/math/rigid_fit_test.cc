#include "kinefit/math/rigid_fit.h"

#include <gtest/gtest.h>

#include <random>

#include "kinefit/common/error.h"
#include "kinefit/math/so3.h"

namespace kinefit {
namespace {

constexpr double kExact = 1e-12;

Pose RandomPose(std::mt19937& rng) {
  std::normal_distribution<double> g;
  Pose X;
  X.R = Quat(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
  X.p = Vec3(g(rng), g(rng), g(rng));
  return X;
}

TEST(RigidFit, RecoversExactTransform) {
  std::mt19937 rng(1);
  std::normal_distribution<double> g(0.0, 0.1);
  for (int trial = 0; trial < 500; ++trial) {
    const Pose X = RandomPose(rng);
    const int n = 3 + trial % 6;
    std::vector<Vec3> local, world;
    for (int i = 0; i < n; ++i) {
      local.emplace_back(g(rng), g(rng), g(rng));
      world.push_back(X * local.back());
    }
    const RigidFitResult fit = FitRigid(local, world);
    EXPECT_LT((fit.X_world_local.R - X.R).cwiseAbs().maxCoeff(), 1e-11);
    EXPECT_LT((fit.X_world_local.p - X.p).norm(), 1e-11);
    EXPECT_LT(fit.rms_m, 1e-11);
    EXPECT_GT(fit.X_world_local.R.determinant(), 0.0);
  }
}

TEST(RigidFit, ReflectionCaseGivesProperRotation) {
  // Coplanar points: the SVD can return a reflection; the fit must not.
  std::mt19937 rng(2);
  const Pose X = RandomPose(rng);
  std::vector<Vec3> local{{0, 0, 0}, {0.1, 0, 0}, {0, 0.1, 0}, {0.1, 0.1, 0}};
  std::vector<Vec3> world;
  for (const auto& p : local) world.push_back(X * p);
  const RigidFitResult fit = FitRigid(local, world);
  EXPECT_NEAR(fit.X_world_local.R.determinant(), 1.0, kExact);
  EXPECT_LT((fit.X_world_local.R - X.R).cwiseAbs().maxCoeff(), 1e-11);
}

TEST(RigidFit, WeightsSelectPoints) {
  // A fourth, wrong point with weight 0 has no influence; with weight 1 it has.
  std::mt19937 rng(3);
  const Pose X = RandomPose(rng);
  std::vector<Vec3> local{{0, 0, 0}, {0.1, 0, 0}, {0, 0.1, 0}, {0, 0, 0.1}};
  std::vector<Vec3> world;
  for (const auto& p : local) world.push_back(X * p);
  world[3] += Vec3(0.05, 0, 0);
  const std::vector<double> w0{1, 1, 1, 0};
  EXPECT_LT((FitRigid(local, world, w0).X_world_local.p - X.p).norm(), 1e-11);
  const std::vector<double> w1{1, 1, 1, 1};
  const RigidFitResult biased = FitRigid(local, world, w1);
  EXPECT_GT((biased.X_world_local.p - X.p).norm(), 1e-3);
  EXPECT_GT(biased.max_m, 0.01);
}

TEST(RigidFit, TooFewPointsIsAnError) {
  std::vector<Vec3> p{{0, 0, 0}, {1, 0, 0}};
  try {
    FitRigid(p, p);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("at least 3"), std::string::npos);
  }
}

TEST(RigidFit, CollinearPointsAreAnError) {
  std::vector<Vec3> p{{0, 0, 0}, {0.1, 0, 0}, {0.2, 0, 0}, {0.3, 1e-9, 0}};
  try {
    FitRigid(p, p);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("collinear"), std::string::npos);
  }
  // Just above the tolerance it works.
  std::vector<Vec3> q{{0, 0, 0}, {0.1, 0, 0}, {0.2, 0, 0}, {0.1, 1e-3, 0}};
  EXPECT_NO_THROW(FitRigid(q, q));
}

TEST(RigidFit, NoisyPointsGiveSmallResidual) {
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0.0, 1e-3);
  const Pose X = RandomPose(rng);
  std::vector<Vec3> local{{0, 0, 0}, {0.1, 0, 0}, {0, 0.1, 0}, {0, 0, 0.1}, {0.1, 0.1, 0.1}};
  std::vector<Vec3> world;
  for (const auto& p : local) world.push_back(X * p + Vec3(noise(rng), noise(rng), noise(rng)));
  const RigidFitResult fit = FitRigid(local, world);
  EXPECT_LT(fit.rms_m, 3e-3);
  EXPECT_LT(LogSO3(fit.X_world_local.R.transpose() * X.R).norm(), 0.05);
}

}  // namespace
}  // namespace kinefit
