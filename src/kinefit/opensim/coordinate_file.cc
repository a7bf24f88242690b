#include "kinefit/opensim/coordinate_file.h"

#include <Eigen/SparseLU>
#include <array>
#include <stdexcept>

#include "kinefit/common/error.h"
#include "kinefit/math/units.h"
#include <algorithm>
#include <cmath>

namespace kinefit::opensim {
namespace {

constexpr int kCoefs = 6;

// d^j/dt^j of t^k at t = 1 (and at t = 0 it is j! when k = j, else 0).
double PowerDerivativeAtOne(int k, int j) {
  double f = 1.0;
  for (int i = 0; i < j; ++i) f *= k - i;
  return k >= j ? f : 0.0;
}

double Factorial(int j) {
  double f = 1.0;
  for (int i = 2; i <= j; ++i) f *= i;
  return f;
}

}  // namespace

NaturalQuinticSpline::NaturalQuinticSpline(std::vector<double> x, const std::vector<double>& y) : x_(std::move(x)) {
  const int n = static_cast<int>(x_.size());
  if (n < 3 || y.size() != x_.size()) throw std::invalid_argument("a natural quintic spline needs at least 3 knots with values");
  for (int i = 1; i < n; ++i) {
    if (!(x_[i] > x_[i - 1])) throw std::invalid_argument("spline knots must increase strictly");
  }
  // Unknowns: per interval i the coefficients a_ik of P_i(t) = Σ a_ik t^k, t = (x − x_i)/h_i.
  // Rows: interpolation at both ends of each interval; continuity of derivatives 1..4 at
  // interior knots (scaled by h_i^j so every row is O(1)); f''' = f'''' = 0 at both ends.
  const int m = n - 1, size = kCoefs * m;
  std::vector<Eigen::Triplet<double>> t;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(size);
  int row = 0;
  for (int i = 0; i < m; ++i) {
    t.emplace_back(row, kCoefs * i, 1.0);
    rhs[row++] = y[static_cast<std::size_t>(i)];
    for (int k = 0; k < kCoefs; ++k) t.emplace_back(row, kCoefs * i + k, 1.0);
    rhs[row++] = y[static_cast<std::size_t>(i + 1)];
  }
  for (int i = 0; i + 1 < m; ++i) {
    const double ratio = (x_[i + 1] - x_[i]) / (x_[i + 2] - x_[i + 1]);
    for (int j = 1; j <= 4; ++j, ++row) {
      for (int k = j; k < kCoefs; ++k) t.emplace_back(row, kCoefs * i + k, PowerDerivativeAtOne(k, j));
      t.emplace_back(row, kCoefs * (i + 1) + j, -std::pow(ratio, j) * Factorial(j));
    }
  }
  for (int j = 3; j <= 4; ++j, ++row) t.emplace_back(row, j, Factorial(j));
  for (int j = 3; j <= 4; ++j, ++row) {
    for (int k = j; k < kCoefs; ++k) t.emplace_back(row, kCoefs * (m - 1) + k, PowerDerivativeAtOne(k, j));
  }
  Eigen::SparseMatrix<double> A(size, size);
  A.setFromTriplets(t.begin(), t.end());
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
  lu.compute(A);
  if (lu.info() != Eigen::Success) throw std::invalid_argument("the spline's system is singular");
  const Eigen::VectorXd a = lu.solve(rhs);
  coef_.assign(a.data(), a.data() + a.size());
}

double NaturalQuinticSpline::Value(double x) const { return Derivative(x, 0); }

double NaturalQuinticSpline::Derivative(double x, int order) const {
  const int m = static_cast<int>(x_.size()) - 1;
  // Outside the knots: the quadratic Taylor polynomial at the end knot.
  if (x < x_.front() || x > x_.back()) {
    const bool low = x < x_.front();
    const double end = low ? x_.front() : x_.back(), d = x - end;
    std::array<double, 3> e{};
    for (int j = 0; j < 3; ++j) e[static_cast<std::size_t>(j)] = Derivative(end, j);
    if (order == 0) return e[0] + d * e[1] + 0.5 * d * d * e[2];
    if (order == 1) return e[1] + d * e[2];
    return order == 2 ? e[2] : 0.0;
  }
  int i = static_cast<int>(std::upper_bound(x_.begin(), x_.end(), x) - x_.begin()) - 1;
  i = std::clamp(i, 0, m - 1);
  const double h = x_[static_cast<std::size_t>(i) + 1] - x_[static_cast<std::size_t>(i)];
  const double u = (x - x_[static_cast<std::size_t>(i)]) / h;
  const double* a = &coef_[static_cast<std::size_t>(kCoefs * i)];
  double v = 0.0;  // Horner on the order-th derivative of Σ a_k t^k
  for (int k = kCoefs - 1; k >= order; --k) v = v * u + a[k] * PowerDerivativeAtOne(k, order);
  return v / std::pow(h, order);
}

std::vector<double> CoordinateFileValues(const io::NumericTable& table, const std::string& file, const OsimCoordinate& coordinate,
                                         const std::vector<double>& times_s) {
  int column = table.Column(coordinate.name);
  for (std::size_t c = 0; column < 0 && c < table.labels.size(); ++c) {
    const std::string& l = table.labels[c];
    const std::string tail = "/" + coordinate.name + "/value";
    if (l.size() > tail.size() && l.compare(l.size() - tail.size(), tail.size(), tail) == 0) column = static_cast<int>(c);
  }
  if (column < 0) {
    throw InputError::InFile(file, "has no column for coordinate '" + coordinate.name +
                                       "', whose coordinate task takes its value from_file: add the column or use "
                                       "default_value or manual_value");
  }
  if (table.time_s.size() < 3) throw InputError::InFile(file, "needs at least 3 rows to interpolate coordinate values");
  const double scale = table.in_degrees && coordinate.motion == MotionType::kRotational ? kRadPerDeg : 1.0;
  std::vector<double> y(table.time_s.size());
  for (std::size_t r = 0; r < y.size(); ++r) y[r] = scale * table.values(static_cast<Eigen::Index>(r), column);
  const NaturalQuinticSpline spline(table.time_s, y);
  std::vector<double> v;
  v.reserve(times_s.size());
  for (double t : times_s) v.push_back(spline.Value(t));
  return v;
}

}  // namespace kinefit::opensim
