#include "kinefit/model/function.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "kinefit/common/error.h"

namespace kinefit {

std::string_view ToString(FunctionKind k) {
  switch (k) {
    case FunctionKind::kConstant: return "constant";
    case FunctionKind::kLinear: return "linear";
    case FunctionKind::kPolynomial: return "polynomial";
    case FunctionKind::kNaturalCubicSpline: return "natural_cubic_spline";
    case FunctionKind::kPiecewiseLinear: return "piecewise_linear";
    case FunctionKind::kMultiplier: return "multiplier";
  }
  return "?";
}

namespace {

void CheckFinite(const std::vector<double>& v, const char* what) {
  for (double a : v) {
    if (!std::isfinite(a)) throw InputError(std::string(what) + " must be finite numbers");
  }
}

void CheckKnots(const std::vector<double>& x, const std::vector<double>& y, const char* kind, std::size_t min_knots) {
  if (x.size() != y.size()) {
    throw InputError(std::string(kind) + ": " + std::to_string(x.size()) + " x values but " + std::to_string(y.size()) +
                     " y values; give one y per x");
  }
  if (x.size() < min_knots) {
    throw InputError(std::string(kind) + ": needs at least " + std::to_string(min_knots) + " knots, got " +
                     std::to_string(x.size()));
  }
  CheckFinite(x, "knot x values");
  CheckFinite(y, "knot y values");
  for (std::size_t i = 1; i < x.size(); ++i) {
    if (!(x[i] > x[i - 1])) {
      std::ostringstream os;
      os << kind << ": knot x values must increase strictly, but x[" << i << "] = " << x[i] << " follows " << x[i - 1];
      throw InputError(os.str());
    }
  }
}

// The interval k with x[k] <= t < x[k+1] (t inside [x.front(), x.back()]).
std::size_t Interval(const std::vector<double>& x, double t) {
  const auto it = std::upper_bound(x.begin(), x.end(), t);
  const auto k = static_cast<std::size_t>(it - x.begin());
  return std::min(k == 0 ? 0 : k - 1, x.size() - 2);
}

}  // namespace

Function Function::Constant(double value) {
  if (!std::isfinite(value)) throw InputError("a constant function's value must be finite");
  Function f;
  f.kind_ = FunctionKind::kConstant;
  f.coefficients_ = {value};
  return f;
}

Function Function::Linear(std::vector<double> slopes, double intercept) {
  if (slopes.empty()) throw InputError("a linear function needs at least one slope");
  CheckFinite(slopes, "linear function coefficients");
  if (!std::isfinite(intercept)) throw InputError("a linear function's intercept must be finite");
  Function f;
  f.kind_ = FunctionKind::kLinear;
  f.coefficients_ = std::move(slopes);
  f.coefficients_.push_back(intercept);
  return f;
}

Function Function::Polynomial(std::vector<double> coefficients_high_first) {
  if (coefficients_high_first.empty()) throw InputError("a polynomial needs at least one coefficient");
  CheckFinite(coefficients_high_first, "polynomial coefficients");
  Function f;
  f.kind_ = FunctionKind::kPolynomial;
  f.coefficients_ = std::move(coefficients_high_first);
  return f;
}

// OpenSim's SimmSpline and NaturalCubicSpline (one interpolant despite the names): a cubic
// spline with the end conditions of Forsythe, Malcolm & Moler (1977): at each end the
// third derivative equals that of the cubic through the four end knots (with 3 knots it is
// zero, which gives the parabola through them; with 2 knots the function is the line).
// Unknowns σᵢ = S''(xᵢ)/6 satisfy, with hᵢ = xᵢ₊₁ − xᵢ and slopes Δᵢ = (yᵢ₊₁ − yᵢ)/hᵢ,
//   hᵢ₋₁σᵢ₋₁ + 2(hᵢ₋₁ + hᵢ)σᵢ + hᵢσᵢ₊₁ = Δᵢ − Δᵢ₋₁   (interior knots),
//   −h₀σ₀ + h₀σ₁ = h₀² D₀,   hₙ₋₂σₙ₋₂ − hₙ₋₂σₙ₋₁ = −hₙ₋₂² Dₙ₋₁   (ends),
// where D are the third divided differences of the four end knots.
Function Function::NaturalCubicSpline(std::vector<double> x, std::vector<double> y) {
  CheckKnots(x, y, "natural_cubic_spline", 2);
  Function f;
  f.kind_ = FunctionKind::kNaturalCubicSpline;
  const std::size_t n = x.size();
  f.b_.assign(n, 0.0);
  f.c_.assign(n, 0.0);
  f.d_.assign(n, 0.0);
  if (n == 2) {
    f.b_[0] = f.b_[1] = (y[1] - y[0]) / (x[1] - x[0]);
  } else {
    std::vector<double> h(n - 1), slope(n - 1), diag(n), rhs(n, 0.0);
    for (std::size_t i = 0; i + 1 < n; ++i) {
      h[i] = x[i + 1] - x[i];
      slope[i] = (y[i + 1] - y[i]) / h[i];
    }
    for (std::size_t i = 1; i + 1 < n; ++i) {
      diag[i] = 2.0 * (h[i - 1] + h[i]);
      rhs[i] = slope[i] - slope[i - 1];
    }
    diag[0] = -h[0];
    diag[n - 1] = -h[n - 2];
    if (n > 3) {
      const double d3_front = (rhs[2] / (x[3] - x[1]) - rhs[1] / (x[2] - x[0])) / (x[3] - x[0]);
      const double d3_back = (rhs[n - 2] / (x[n - 1] - x[n - 3]) - rhs[n - 3] / (x[n - 2] - x[n - 4])) / (x[n - 1] - x[n - 4]);
      rhs[0] = h[0] * h[0] * d3_front;
      rhs[n - 1] = -h[n - 2] * h[n - 2] * d3_back;
    }
    // Tridiagonal solve (off-diagonals hᵢ), Thomas algorithm.
    for (std::size_t i = 1; i < n; ++i) {
      const double m = h[i - 1] / diag[i - 1];
      diag[i] -= m * h[i - 1];
      rhs[i] -= m * rhs[i - 1];
    }
    std::vector<double> sigma(n);
    sigma[n - 1] = rhs[n - 1] / diag[n - 1];
    for (std::size_t i = n - 1; i-- > 0;) sigma[i] = (rhs[i] - h[i] * sigma[i + 1]) / diag[i];
    for (std::size_t i = 0; i + 1 < n; ++i) {
      f.b_[i] = slope[i] - h[i] * (sigma[i + 1] + 2.0 * sigma[i]);
      f.c_[i] = 3.0 * sigma[i];
      f.d_[i] = (sigma[i + 1] - sigma[i]) / h[i];
    }
    f.b_[n - 1] = slope[n - 2] + h[n - 2] * (sigma[n - 2] + 2.0 * sigma[n - 1]);
    f.c_[n - 1] = 3.0 * sigma[n - 1];
  }
  f.x_ = std::move(x);
  f.y_ = std::move(y);
  return f;
}

Function Function::PiecewiseLinear(std::vector<double> x, std::vector<double> y) {
  CheckKnots(x, y, "piecewise_linear", 2);
  Function f;
  f.kind_ = FunctionKind::kPiecewiseLinear;
  const std::size_t n = x.size();
  f.b_.resize(n);
  for (std::size_t i = 0; i + 1 < n; ++i) f.b_[i] = (y[i + 1] - y[i]) / (x[i + 1] - x[i]);
  f.b_[n - 1] = f.b_[n - 2];  // beyond the last knot: the last segment's slope
  f.x_ = std::move(x);
  f.y_ = std::move(y);
  return f;
}

Function Function::Multiplier(double scale, Function inner) {
  if (!std::isfinite(scale)) throw InputError("a multiplier function's scale must be finite");
  if (inner.num_arguments() > 1) throw InputError("a multiplier function wraps a function of one argument");
  Function f;
  f.kind_ = FunctionKind::kMultiplier;
  f.scale_ = scale;
  f.inner_ = std::make_shared<const Function>(std::move(inner));
  return f;
}

int Function::num_arguments() const {
  switch (kind_) {
    case FunctionKind::kConstant: return 0;
    case FunctionKind::kLinear: return static_cast<int>(coefficients_.size()) - 1;
    default: return 1;
  }
}

bool Function::IsIdentity() const {
  return kind_ == FunctionKind::kLinear && coefficients_.size() == 2 && coefficients_[0] == 1.0 &&
         coefficients_[1] == 0.0;
}

double Function::Evaluate(const double* x, double* dfdx) const {
  if (kind_ == FunctionKind::kConstant) return coefficients_[0];
  if (kind_ == FunctionKind::kLinear) {
    const std::size_t n = coefficients_.size() - 1;
    double v = coefficients_[n];
    for (std::size_t i = 0; i < n; ++i) {
      v += coefficients_[i] * x[i];
      if (dfdx) dfdx[i] = coefficients_[i];
    }
    return v;
  }
  return EvaluateOne(x[0], dfdx);
}

double Function::EvaluateOne(double t, double* dfdx) const {
  double slope = 0.0, value = 0.0;
  switch (kind_) {
    case FunctionKind::kPolynomial:
      for (double c : coefficients_) {  // Horner, carrying the derivative along
        slope = slope * t + value;
        value = value * t + c;
      }
      break;
    case FunctionKind::kNaturalCubicSpline:
    case FunctionKind::kPiecewiseLinear: {
      const std::size_t n = x_.size();
      if (t <= x_.front() || t >= x_.back()) {  // linear beyond the ends, with the end slopes
        const std::size_t e = t <= x_.front() ? 0 : n - 1;
        slope = b_[e];
        value = y_[e] + (t - x_[e]) * slope;
        break;
      }
      const std::size_t k = Interval(x_, t);
      const double dt = t - x_[k];
      if (kind_ == FunctionKind::kPiecewiseLinear) {
        slope = b_[k];
        value = y_[k] + dt * slope;
      } else {
        slope = b_[k] + dt * (2.0 * c_[k] + 3.0 * dt * d_[k]);
        value = y_[k] + dt * (b_[k] + dt * (c_[k] + dt * d_[k]));
      }
      break;
    }
    case FunctionKind::kMultiplier:
      value = scale_ * inner_->Evaluate(t, &slope);
      slope *= scale_;
      break;
    default: break;
  }
  if (dfdx) *dfdx = slope;
  return value;
}

std::string Function::Describe() const {
  std::ostringstream os;
  os << ToString(kind_);
  switch (kind_) {
    case FunctionKind::kConstant: os << " " << coefficients_[0]; break;
    case FunctionKind::kLinear:
    case FunctionKind::kPolynomial: os << " (" << coefficients_.size() << " coefficients)"; break;
    case FunctionKind::kNaturalCubicSpline:
    case FunctionKind::kPiecewiseLinear:
      os << " (" << x_.size() << " knots on [" << x_.front() << ", " << x_.back() << "])";
      break;
    case FunctionKind::kMultiplier: os << " " << scale_ << " × " << inner_->Describe(); break;
  }
  return os.str();
}

}  // namespace kinefit
