// Scalar functions of joint coordinates, as biomechanical models use them: the spatial
// axes of custom joints (a knee that translates along a spline of its flexion angle) and
// coordinate couplers (a patella that follows the knee). Evaluation returns the value and
// the first derivative and never allocates, so it can run in the per-frame solve.
//
// The kinds are OpenSim's (same semantics, same extrapolation): Constant, LinearFunction,
// PolynomialFunction, SimmSpline / NaturalCubicSpline (one interpolant: natural cubic
// spline, linear beyond the end knots), PiecewiseLinearFunction and MultiplierFunction.
// `linear` also takes several arguments (Σ aᵢ xᵢ + b), which is what a transform axis
// driven by several coordinates needs.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace kinefit {

enum class FunctionKind { kConstant, kLinear, kPolynomial, kNaturalCubicSpline, kPiecewiseLinear, kMultiplier };
std::string_view ToString(FunctionKind k);

class Function {
 public:
  // Builders; each throws InputError saying what is wrong (knots not increasing, ...).
  static Function Constant(double value);
  // slopes.size() arguments: f(x) = Σ slopes[i] x[i] + intercept.
  static Function Linear(std::vector<double> slopes, double intercept);
  static Function Identity() { return Linear({1.0}, 0.0); }
  // OpenSim's order: highest power first (c0 xⁿ + c1 xⁿ⁻¹ + … + cn).
  static Function Polynomial(std::vector<double> coefficients_high_first);
  static Function NaturalCubicSpline(std::vector<double> x, std::vector<double> y);
  static Function PiecewiseLinear(std::vector<double> x, std::vector<double> y);
  static Function Multiplier(double scale, Function inner);

  FunctionKind kind() const { return kind_; }
  int num_arguments() const;  // 0 (constant), 1, or slopes.size() for linear
  bool IsConstant() const { return kind_ == FunctionKind::kConstant; }
  bool IsIdentity() const;    // linear, one argument, slope 1, intercept 0

  // f(x[0..num_arguments())) and, when `dfdx` is not null, ∂f/∂xᵢ into dfdx[0..num_arguments()).
  // (Pointer and count rather than std::span: the Simbody baseline in bench/ is C++17.)
  double Evaluate(const double* x, double* dfdx) const;
  // One-argument shorthand.
  double Evaluate(double x, double* dfdx = nullptr) const { return Evaluate(&x, dfdx); }

  // The parameters as written in files (for round trips and `model show`).
  const std::vector<double>& coefficients() const { return coefficients_; }  // constant: {v}; linear: slopes…, intercept
  const std::vector<double>& x() const { return x_; }
  const std::vector<double>& y() const { return y_; }
  double scale() const { return scale_; }
  const Function* inner() const { return inner_.get(); }
  std::string Describe() const;  // "natural cubic spline (5 knots on [-2.09, 0.17])"

 private:
  double EvaluateOne(double x, double* dfdx) const;
  FunctionKind kind_ = FunctionKind::kConstant;
  std::vector<double> coefficients_;
  std::vector<double> x_, y_, b_, c_, d_;  // knots; spline: y + b·h + c·h² + d·h³ on each interval
  double scale_ = 1.0;
  std::shared_ptr<const Function> inner_;  // multiplier; immutable, so sharing is safe
};

}  // namespace kinefit
