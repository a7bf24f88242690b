#include "kinefit/model/function.h"

#include <gtest/gtest.h>

#include <cmath>

#include "kinefit/common/error.h"

namespace kinefit {
namespace {

// Central difference of f at x with step h: error O(h²·f''') ≈ 1e-12 for these smooth pieces.
double NumericSlope(const Function& f, double x, double h = 1e-6) { return (f.Evaluate(x + h) - f.Evaluate(x - h)) / (2 * h); }

TEST(Function, ConstantLinearPolynomial) {
  EXPECT_EQ(Function::Constant(2.5).Evaluate(7.0), 2.5);
  double d = 0;
  EXPECT_DOUBLE_EQ(Function::Linear({3.0}, -1.0).Evaluate(2.0, &d), 5.0);
  EXPECT_DOUBLE_EQ(d, 3.0);
  // OpenSim's order: highest power first: 2x³ − x + 4.
  const Function p = Function::Polynomial({2.0, 0.0, -1.0, 4.0});
  EXPECT_DOUBLE_EQ(p.Evaluate(1.5, &d), 2 * 3.375 - 1.5 + 4);
  EXPECT_DOUBLE_EQ(d, 6 * 2.25 - 1);
  // Several arguments: 2a − 3b + 1.
  const Function l = Function::Linear({2.0, -3.0}, 1.0);
  const double x[2] = {0.5, 2.0};
  double g[2];
  EXPECT_DOUBLE_EQ(l.Evaluate(x, g), 1.0 - 6.0 + 1.0);
  EXPECT_EQ(g[0], 2.0);
  EXPECT_EQ(g[1], -3.0);
  EXPECT_EQ(l.num_arguments(), 2);
}

TEST(Function, SplineReproducesACubicExactly) {
  // The FMM end conditions match the third derivative of the cubic through the four end
  // knots, so cubic data give that cubic back everywhere between the knots (unlike a
  // natural spline, which would force S'' = 0 at the ends).
  auto cubic = [](double t) { return 0.3 * t * t * t - 1.2 * t * t + 0.5 * t - 0.7; };
  std::vector<double> x{-2.0, -1.3, -0.2, 0.4, 1.1, 2.5}, y;
  for (double t : x) y.push_back(cubic(t));
  const Function s = Function::NaturalCubicSpline(x, y);
  for (double t = -2.0; t <= 2.5; t += 0.137) {
    double d = 0;
    EXPECT_NEAR(s.Evaluate(t, &d), cubic(t), 1e-12) << t;
    EXPECT_NEAR(d, 0.9 * t * t - 2.4 * t + 0.5, 1e-11) << t;
  }
}

TEST(Function, SplineWithThreeKnotsIsTheParabolaAndExtrapolatesLinearly) {
  const Function s = Function::NaturalCubicSpline({0.0, 1.0, 3.0}, {1.0, 2.0, 10.0});
  // Parabola through (0,1), (1,2), (3,10): y = x² + 1.
  for (double t : {0.0, 0.5, 1.0, 2.2, 3.0}) EXPECT_NEAR(s.Evaluate(t), t * t + 1.0, 1e-12) << t;
  // Beyond the ends: the line with the end slope (2·3 = 6 at x = 3, 0 at x = 0).
  EXPECT_NEAR(s.Evaluate(4.0), 10.0 + 6.0, 1e-12);
  EXPECT_NEAR(s.Evaluate(-1.0), 1.0, 1e-12);
  double d = 0;
  s.Evaluate(5.0, &d);
  EXPECT_NEAR(d, 6.0, 1e-12);
}

TEST(Function, SplinePassesThroughItsKnotsWithContinuousSlope) {
  const std::vector<double> x{-2.094, -1.5, -1.0, -0.5, -0.2, 0.0, 0.17};
  const std::vector<double> y{-0.0032, 0.00179, 0.00411, 0.0041, 0.00212, -0.001, -0.0031};
  const Function s = Function::NaturalCubicSpline(x, y);
  for (std::size_t i = 0; i < x.size(); ++i) EXPECT_NEAR(s.Evaluate(x[i]), y[i], 1e-15);
  for (std::size_t i = 1; i + 1 < x.size(); ++i) {
    double left = 0, right = 0;
    s.Evaluate(x[i] - 1e-12, &left);
    s.Evaluate(x[i] + 1e-12, &right);
    EXPECT_NEAR(left, right, 1e-9);
  }
  for (double t = -2.5; t < 0.6; t += 0.0731) {
    double d = 0;
    s.Evaluate(t, &d);
    EXPECT_NEAR(d, NumericSlope(s, t), 1e-8) << t;
  }
}

TEST(Function, PiecewiseLinearAndMultiplier) {
  const Function p = Function::PiecewiseLinear({0.0, 1.0, 2.0}, {0.0, 2.0, 1.0});
  double d = 0;
  EXPECT_DOUBLE_EQ(p.Evaluate(0.5, &d), 1.0);
  EXPECT_DOUBLE_EQ(d, 2.0);
  EXPECT_DOUBLE_EQ(p.Evaluate(1.5, &d), 1.5);
  EXPECT_DOUBLE_EQ(d, -1.0);
  EXPECT_DOUBLE_EQ(p.Evaluate(3.0), 0.0);  // last slope continued
  EXPECT_DOUBLE_EQ(p.Evaluate(-1.0), -2.0);
  const Function m = Function::Multiplier(0.5, p);
  EXPECT_DOUBLE_EQ(m.Evaluate(0.5, &d), 0.5);
  EXPECT_DOUBLE_EQ(d, 1.0);
}

TEST(Function, BadKnotsAreRefusedWithTheReason) {
  try {
    Function::NaturalCubicSpline({0.0, 1.0, 1.0}, {0, 1, 2});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("increase strictly"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Function::PiecewiseLinear({0.0, 1.0}, {0.0}), InputError);
  EXPECT_THROW(Function::Constant(NAN), InputError);
  EXPECT_THROW(Function::NaturalCubicSpline({0.0}, {1.0}), InputError);
}

}  // namespace
}  // namespace kinefit
