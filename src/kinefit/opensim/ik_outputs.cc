#include "kinefit/opensim/ik_outputs.h"

#include <numbers>

#include "kinefit/common/error.h"
#include "kinefit/common/text.h"
#include "kinefit/math/units.h"

namespace kinefit::opensim {

namespace {

void CheckRows(std::span<const double> time_s, const Eigen::MatrixXd& values, Eigen::Index cols, const char* what) {
  if (values.rows() != static_cast<Eigen::Index>(time_s.size()) || values.cols() != cols) {
    throw InputError(std::string(what) + ": values are " + std::to_string(values.rows()) + "x" +
                     std::to_string(values.cols()) + ", expected " + std::to_string(time_s.size()) + "x" +
                     std::to_string(cols) + " (times x columns)");
  }
}

io::NumericTable Table(std::string name, std::span<const double> time_s, bool in_degrees) {
  io::NumericTable t;
  t.name = std::move(name);
  t.in_degrees = in_degrees;
  t.header = {{"version", "1"}};
  t.time_s.assign(time_s.begin(), time_s.end());
  return t;
}

}  // namespace

io::NumericTable IkMotionTable(std::span<const double> time_s, const std::vector<OsimCoordinate>& coordinates,
                               const Eigen::MatrixXd& values_si) {
  CheckRows(time_s, values_si, static_cast<Eigen::Index>(coordinates.size()), "IK motion");
  io::NumericTable t = Table("Coordinates", time_s, true);
  // The description OpenSim's Kinematics analysis writes.
  t.comments = {"Units are S.I. units (second, meters, Newtons, ...)", "Angles are in degrees."};
  t.values = values_si;
  for (std::size_t c = 0; c < coordinates.size(); ++c) {
    t.labels.push_back(coordinates[c].name);
    // OpenSim converts only rotational coordinates; coupled ones stay as they are.
    if (coordinates[c].motion == MotionType::kRotational) t.values.col(static_cast<Eigen::Index>(c)) *= kDegPerRad;
  }
  return t;
}

io::NumericTable IkMarkerErrorsTable(std::span<const double> time_s, const Eigen::MatrixXd& squared_errors_m2) {
  CheckRows(time_s, squared_errors_m2, squared_errors_m2.cols(), "IK marker errors");
  io::NumericTable t = Table("Model Marker Errors from IK", time_s, false);
  t.labels = {"total_squared_error", "marker_error_RMS", "marker_error_max"};
  t.values.resize(squared_errors_m2.rows(), 3);
  const auto n = static_cast<double>(squared_errors_m2.cols());
  for (Eigen::Index r = 0; r < squared_errors_m2.rows(); ++r) {
    const double total = squared_errors_m2.row(r).sum();
    t.values(r, 0) = total;
    t.values(r, 1) = n > 0 ? std::sqrt(total / n) : 0.0;
    t.values(r, 2) = n > 0 ? std::sqrt(squared_errors_m2.row(r).maxCoeff()) : 0.0;
  }
  return t;
}

io::NumericTable ImuOrientationErrorsTable(std::span<const double> time_s, const std::vector<std::string>& imus,
                                           const Eigen::MatrixXd& errors_rad) {
  CheckRows(time_s, errors_rad, static_cast<Eigen::Index>(imus.size()), "IMU orientation errors");
  io::NumericTable t = Table("Orientation Errors from IK", time_s, false);
  t.labels = imus;
  t.values = errors_rad;
  return t;
}

io::NumericTable IkMarkerLocationsTable(std::span<const double> time_s, const std::vector<std::string>& markers,
                                        const Eigen::MatrixXd& locations_m) {
  CheckRows(time_s, locations_m, 3 * static_cast<Eigen::Index>(markers.size()), "IK marker locations");
  io::NumericTable t = Table("Model Marker Locations from IK", time_s, false);
  for (const auto& m : markers) {
    for (const char* suffix : {"_tx", "_ty", "_tz"}) t.labels.push_back(m + suffix);
  }
  t.values = locations_m;
  return t;
}

Eigen::MatrixXd MotionToSi(const io::NumericTable& motion, const std::vector<OsimCoordinate>& coordinates,
                           const std::string& file) {
  Eigen::MatrixXd q(motion.values.rows(), static_cast<Eigen::Index>(coordinates.size()));
  std::vector<std::string> missing;
  for (std::size_t c = 0; c < coordinates.size(); ++c) {
    const int column = motion.Column(coordinates[c].name);
    if (column < 0) {
      missing.push_back(coordinates[c].name);
      continue;
    }
    const double scale = motion.in_degrees && coordinates[c].motion == MotionType::kRotational ? 1 / kDegPerRad : 1.0;
    q.col(static_cast<Eigen::Index>(c)) = scale * motion.values.col(column);
  }
  if (!missing.empty()) {
    throw InputError::InFile(file, "no column for coordinate(s) " + Join(missing) +
                                       "; expected one column per coordinate of the model");
  }
  return q;
}

std::string IkMarkerErrorsFileName(const std::string& tool_name) { return tool_name + "_ik_marker_errors.sto"; }
std::string IkMarkerLocationsFileName(const std::string& tool_name) {
  return tool_name + "_ik_model_marker_locations.sto";
}

std::string ImuOrientationErrorsFileName(const std::string& tool_name) { return tool_name + "_orientationErrors.sto"; }

}  // namespace kinefit::opensim
