// The values of `from_file` coordinate tasks: OpenSim's IK tool reads <coordinate_file>
// (a .mot or .sto; rotational columns converted when inDegrees=yes), fits each column
// with a GCVSpline of degree 5 and error variance 0 — the interpolating natural quintic
// spline — and evaluates it at each frame's time.
#pragma once

#include <string>
#include <vector>

#include "kinefit/io/sto.h"
#include "kinefit/opensim/osim_model.h"

namespace kinefit::opensim {

// The natural quintic spline through (x_i, y_i): C⁴, quintic between knots, third and
// fourth derivatives zero at both ends, and the quadratic those end conditions leave
// outside [x_0, x_n-1] (so it reproduces any quadratic exactly). Needs ≥ 3 strictly
// increasing knots; throws std::invalid_argument otherwise.
class NaturalQuinticSpline {
 public:
  NaturalQuinticSpline(std::vector<double> x, const std::vector<double>& y);
  double Value(double x) const;
  double Derivative(double x, int order) const;  // order 0..5

 private:
  std::vector<double> x_;
  std::vector<double> coef_;  // per interval: 6 coefficients in t = (x − x_i)/h_i
};

// Per frame time, the value (SI) of `coordinate` in `table` (read from `file`): its
// column is the coordinate's name, or OpenSim 4's state path ".../NAME/value". Throws
// InputError naming the file when the column is missing or the file has < 3 rows.
std::vector<double> CoordinateFileValues(const io::NumericTable& table, const std::string& file,
                                         const OsimCoordinate& coordinate, const std::vector<double>& times_s);

}  // namespace kinefit::opensim
