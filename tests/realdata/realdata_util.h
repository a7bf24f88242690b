// Helpers for the real-recording pipeline tests: lab files through a sensor map, the
// lower-limb model with the map's sensors, per-frame marker errors and curve comparison.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <string>
#include <vector>

#include "kinefit/results/outputs.h"
#include "kinefit/ik/tracking.h"
#include "kinefit/io/sto.h"
#include "kinefit/math/so3.h"
#include "kinefit/math/units.h"
#include "kinefit/model/model_file.h"
#include "kinefit/motion/lab_files.h"
#include "kinefit/motion/sensor_map.h"
#include "run_kinefit.h"
#include "test_util.h"

namespace kinefit::testing {

// A lab file as the map's sensors.
inline Measurements Mapped(const std::string& relative, const SensorMap& map) {
  return ApplySensorMap(map, LoadMeasurements(SharedData(relative)));
}

// The generic lower-limb model with the map's sensors present in `data`; their placements
// are the map's (approximate or identity): calibration replaces them.
inline Model LowerLimbWithMap(const SensorMap& map, const Measurements& data) {
  const Model generic = LoadModel("lower-limb");
  return WithSensors(generic, SensorSpecsFromMap(map, generic, &data));
}

// Per-frame RMS and maximum of the position errors of the sensors seen in that frame.
struct FrameErrors {
  std::vector<double> rms_m, max_m;
  double MeanRms() const {
    double s = 0.0;
    for (double x : rms_m) s += x;
    return rms_m.empty() ? 0.0 : s / static_cast<double>(rms_m.size());
  }
  double WorstRms() const { return rms_m.empty() ? 0.0 : *std::max_element(rms_m.begin(), rms_m.end()); }
  double WorstMax() const { return max_m.empty() ? 0.0 : *std::max_element(max_m.begin(), max_m.end()); }
  double MeanMax() const {
    double s = 0.0;
    for (double x : max_m) s += x;
    return max_m.empty() ? 0.0 : s / static_cast<double>(max_m.size());
  }
};

// Frames whose time lies in [t0, t1].
inline FrameErrors PositionErrors(const TrackingResult& r, double t0 = -1e300, double t1 = 1e300) {
  FrameErrors e;
  for (Eigen::Index f = 0; f < r.position_error_m.rows(); ++f) {
    const double t = r.time_s[static_cast<std::size_t>(f)];
    if (t < t0 - 1e-9 || t > t1 + 1e-9) continue;
    double sum = 0.0, worst = 0.0;
    int n = 0;
    for (Eigen::Index s = 0; s < r.position_error_m.cols(); ++s) {
      const double x = r.position_error_m(f, s);
      if (x < 0.0) continue;  // no sample, or not a position sensor
      sum += x * x;
      worst = std::max(worst, x);
      ++n;
    }
    if (n == 0) continue;
    e.rms_m.push_back(std::sqrt(sum / n));
    e.max_m.push_back(worst);
  }
  return e;
}

// Bryant angle `axis` (0..2) of joint `name` in every frame, degrees.
inline std::vector<double> JointAngleDeg(const Model& model, const TrackingResult& r, const std::string& name, int axis) {
  const int j = model.FindJoint(name);
  EXPECT_GE(j, 0) << name;
  std::vector<double> out;
  for (const State& s : r.states) out.push_back(Bryant123FromMatrix(s.R_jointP_jointC[static_cast<std::size_t>(j)])[axis] * kDegPerRad);
  return out;
}

// Two curves on the same times, compared after removing each one's mean (the joint
// frames of two models differ by a constant rotation, thesis 9.6).
struct CurveComparison {
  double pearson = 0.0, rms_deg = 0.0, range_a_deg = 0.0, range_b_deg = 0.0;
  double offset_deg = 0.0;  // mean of a − mean of b
};
inline CurveComparison CompareCurves(const std::vector<double>& a, const std::vector<double>& b) {
  CurveComparison c;
  const std::size_t n = std::min(a.size(), b.size());
  if (n < 2) return c;
  double ma = 0.0, mb = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    ma += a[i] / n;
    mb += b[i] / n;
  }
  double saa = 0.0, sbb = 0.0, sab = 0.0, sdd = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double da = a[i] - ma, db = b[i] - mb;
    saa += da * da;
    sbb += db * db;
    sab += da * db;
    sdd += (da - db) * (da - db);
  }
  c.pearson = sab / std::sqrt(saa * sbb);
  c.offset_deg = ma - mb;
  c.rms_deg = std::sqrt(sdd / n);
  c.range_a_deg = *std::max_element(a.begin(), a.begin() + n) - *std::min_element(a.begin(), a.begin() + n);
  c.range_b_deg = *std::max_element(b.begin(), b.begin() + n) - *std::min_element(b.begin(), b.begin() + n);
  return c;
}

// Column `label` of an OpenSim table, linearly interpolated at `times` (inside its span).
inline std::vector<double> ColumnAt(const io::NumericTable& table, const std::string& label, const std::vector<double>& times) {
  const auto it = std::find(table.labels.begin(), table.labels.end(), label);
  EXPECT_NE(it, table.labels.end()) << label;
  const auto c = static_cast<Eigen::Index>(it - table.labels.begin());
  std::vector<double> out;
  for (double t : times) {
    std::size_t k = 1;
    while (k + 1 < table.time_s.size() && table.time_s[k] < t) ++k;
    const double t0 = table.time_s[k - 1], t1 = table.time_s[k];
    const double u = std::clamp((t - t0) / (t1 - t0), 0.0, 1.0);
    out.push_back((1.0 - u) * table.values(static_cast<Eigen::Index>(k - 1), c) + u * table.values(static_cast<Eigen::Index>(k), c));
  }
  return out;
}

// With KINEFIT_REALDATA_OUT set (scripts/plot-real-data sets it), the run's outputs
// (joint_angles.csv, ...) go to $KINEFIT_REALDATA_OUT/<name> for the plots in docs/img.
inline void MaybeWriteOutputs(const std::string& name, const Model& model, const TrackingResult& r) {
  const char* dir = std::getenv("KINEFIT_REALDATA_OUT");
  if (dir == nullptr || *dir == '\0') return;
  RunInfo info;
  info.model_name = model.name();
  info.data_path = name;
  info.angles = AngleConvention::kBryant;  // the columns scripts/plot-real-data plots
  WriteTrackingOutputs(std::filesystem::path(dir) / name, model, r, info, nullptr);
}

}  // namespace kinefit::testing
