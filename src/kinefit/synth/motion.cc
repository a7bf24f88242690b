#include "kinefit/synth/motion.h"

#include "kinefit/kinematics/clinical_angles.h"

#include <cmath>
#include <functional>
#include <map>

#include "kinefit/common/error.h"
#include "kinefit/common/text.h"
#include "kinefit/kinematics/clinical_angles.h"
#include "kinefit/math/resample.h"
#include "kinefit/math/so3.h"
#include "kinefit/math/units.h"

namespace kinefit {

namespace {

// Standing pelvis height: hip centre above the ankle by thigh + shank, ankle 8 cm above
// the floor.
constexpr double kStandingPelvisHeight_m = 0.4097 + 0.3430 + 0.08;

// C²-smooth step from 0 (t ≤ t0) to 1 (t ≥ t1).
double SmoothStep(double t, double t0, double t1) {
  if (t <= t0) return 0.0;
  if (t >= t1) return 1.0;
  const double x = (t - t0) / (t1 - t0);
  return x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
}
// A smooth bump: 0 outside [t0, t1], 1 at its middle.
double Bump(double t, double t0, double t1) {
  if (t <= t0 || t >= t1) return 0.0;
  const double x = (t - t0) / (t1 - t0);
  return 0.5 * (1.0 - std::cos(2.0 * M_PI * x));
}

// Built-in motions write into a map label → value (radians, metres).
using Pose6 = std::map<std::string, double>;
using MotionFn = std::function<void(double t, Pose6&)>;

struct BuiltinMotion {
  double duration_s;
  MotionFn fn;
};

void Standing(Pose6& q) { q["Pelvis_tz"] = kStandingPelvisHeight_m; }

// Sitting down (thesis 9.1): stand 1 s, sit down over 3.5 s, sit 1.5 s. Pelvis lowers
// ≈ 0.4 m and moves back, hips and knees flex to ≈ 90°, ankles dorsiflex ≈ 15°, with
// small ab/adduction, axial rotations and a lateral sway so the motion is not planar.
void SitDown(double t, Pose6& q) {
  const double s = SmoothStep(t, 1.0, 4.5);
  const double b = Bump(t, 1.0, 4.5);
  Standing(q);
  q["Pelvis_tx"] = 0.012 * std::sin(2.0 * M_PI * t / 6.0);
  q["Pelvis_ty"] = -0.22 * s;
  q["Pelvis_tz"] = kStandingPelvisHeight_m - 0.40 * s;
  q["Pelvis_1"] = (-18.0 * b - 4.0 * s) * kRadPerDeg;   // forward lean of the pelvis while rising off
  q["Pelvis_2"] = 2.0 * std::sin(2.0 * M_PI * t / 4.0) * kRadPerDeg;
  q["Pelvis_3"] = 3.0 * s * kRadPerDeg;
  for (const char* side : {"L", "R"}) {
    const double m = side[0] == 'L' ? 1.0 : -1.0;  // mirror ab/adduction and axial rotation
    const double asym = side[0] == 'L' ? 1.0 : 0.93;
    const std::string S(side);
    q[S + "Hip_1"] = (88.0 * asym * s + 10.0 * b) * kRadPerDeg;
    q[S + "Hip_2"] = m * (-4.0 * s - 2.0 * b) * kRadPerDeg;
    q[S + "Hip_3"] = m * (-7.0 * s + 2.0 * std::sin(2.0 * M_PI * t / 5.0)) * kRadPerDeg;
    q[S + "Knee_1"] = (-92.0 * asym * s - 8.0 * b) * kRadPerDeg;
    q[S + "Knee_2"] = m * 3.0 * s * kRadPerDeg;
    q[S + "Knee_3"] = m * (5.0 * s + 1.5 * b) * kRadPerDeg;
    q[S + "Ankle_1"] = (15.0 * s + 6.0 * b) * kRadPerDeg;
    q[S + "Ankle_2"] = m * (2.0 * s - 3.0 * b) * kRadPerDeg;
    q[S + "Ankle_3"] = m * 4.0 * s * kRadPerDeg;
  }
}

// Calibration exercises start with 1 s in the reference posture (frames coincide with the
// model's), then move one joint pair at a time through large rotations (thesis 6.7).
// Every movement fades in and out smoothly.
void CalibHips(double t, Pose6& q, double t0) {
  Standing(q);
  const char* sides[] = {"L", "R"};
  for (int k = 0; k < 2; ++k) {
    const double a = t0 + 1.0 + 8.0 * k;  // each leg 8 s
    if (t < a || t > a + 8.0) continue;
    const double u = t - a;
    const double env = SmoothStep(u, 0.0, 1.0) * (1.0 - SmoothStep(u, 7.0, 8.0));
    const double w = 2.0 * M_PI / 3.0;  // star then circle
    const std::string S(sides[k]);
    const double m = k == 0 ? -1.0 : 1.0;  // abduction moves the left leg to the left (−)
    q[S + "Hip_1"] = env * (35.0 * std::sin(w * u)) * kRadPerDeg;
    q[S + "Hip_2"] = env * m * (20.0 * (1.0 - std::cos(w * u)) * 0.5 + 12.0 * std::sin(0.5 * w * u)) * kRadPerDeg;
    q[S + "Hip_3"] = env * 20.0 * std::sin(0.7 * w * u) * kRadPerDeg;
  }
}

void CalibKnees(double t, Pose6& q, double t0) {
  Standing(q);
  const char* sides[] = {"L", "R"};
  for (int k = 0; k < 2; ++k) {
    const double a = t0 + 1.0 + 6.0 * k;
    if (t < a || t > a + 6.0) continue;
    const double u = t - a;
    const double env = SmoothStep(u, 0.0, 1.0) * (1.0 - SmoothStep(u, 5.0, 6.0));
    const double w = 2.0 * M_PI / 2.0;
    const std::string S(sides[k]);
    q[S + "Hip_1"] = env * 30.0 * kRadPerDeg;  // thigh lifted so the shank swings freely
    q[S + "Knee_1"] = -env * 45.0 * (1.0 - std::cos(w * u)) * kRadPerDeg;
    q[S + "Knee_2"] = env * 10.0 * std::sin(0.5 * w * u) * kRadPerDeg;  // the ≈10° about axis 2 (thesis 9.5)
    q[S + "Knee_3"] = env * 8.0 * std::sin(0.8 * w * u) * kRadPerDeg;
  }
}

void CalibAnkles(double t, Pose6& q, double t0) {
  Standing(q);
  const char* sides[] = {"L", "R"};
  for (int k = 0; k < 2; ++k) {
    const double a = t0 + 1.0 + 6.0 * k;
    if (t < a || t > a + 6.0) continue;
    const double u = t - a;
    const double env = SmoothStep(u, 0.0, 1.0) * (1.0 - SmoothStep(u, 5.0, 6.0));
    const double w = 2.0 * M_PI / 2.5;
    const std::string S(sides[k]);
    q[S + "Hip_1"] = env * 20.0 * kRadPerDeg;  // foot off the floor
    q[S + "Knee_1"] = -env * 20.0 * kRadPerDeg;
    q[S + "Ankle_1"] = env * 25.0 * std::sin(w * u) * kRadPerDeg;
    q[S + "Ankle_2"] = env * 20.0 * std::cos(w * u) * kRadPerDeg - env * 20.0 * kRadPerDeg * (1.0 - SmoothStep(u, 0.0, 0.5));
    q[S + "Ankle_3"] = env * 12.0 * std::sin(0.6 * w * u) * kRadPerDeg;
  }
}

// Walking overground at 1.2 m/s (gait cycles in the report): six strides of 1.1 s, the
// left leg half a stride behind the right. The thigh swings from 30° flexion at the
// start of the cycle to 10° extension, reached at 60 % (the phase is warped so that
// extension comes late, as at foot off); the knee flexes ≈ 15° in loading and ≈ 60° in
// swing; the pelvis bobs, sways and rotates a little, so the motion is not planar.
void Walk(double t, Pose6& q) {
  constexpr double kStride_s = 1.1, kSpeed_mps = 1.2;
  Standing(q);
  const double phase = 2.0 * M_PI * t / kStride_s;
  q["Pelvis_ty"] = kSpeed_mps * t;
  q["Pelvis_tz"] = kStandingPelvisHeight_m - 0.03 + 0.012 * std::cos(2.0 * phase);
  q["Pelvis_tx"] = 0.015 * std::sin(phase);
  q["Pelvis_2"] = 3.0 * std::sin(phase) * kRadPerDeg;
  q["Pelvis_3"] = 5.0 * std::cos(phase) * kRadPerDeg;
  for (const char* side : {"R", "L"}) {
    const double u = std::fmod(t / kStride_s + (side[0] == 'L' ? 0.5 : 0.0), 1.0);  // cycle fraction
    const double w = 2.0 * M_PI * u - 0.347 * (1.0 - std::cos(2.0 * M_PI * u));  // π at u = 0.6
    const double m = side[0] == 'L' ? 1.0 : -1.0;
    const std::string S(side);
    q[S + "Hip_1"] = (10.0 + 20.0 * std::cos(w)) * kRadPerDeg;
    q[S + "Hip_2"] = m * 3.0 * std::sin(w) * kRadPerDeg;
    q[S + "Knee_1"] = -(5.0 + 12.0 * Bump(u, 0.0, 0.3) + 55.0 * Bump(u, 0.55, 1.0)) * kRadPerDeg;
    q[S + "Ankle_1"] = (5.0 * std::sin(w) - 10.0 * Bump(u, 0.5, 0.75)) * kRadPerDeg;
  }
}

const std::map<std::string, BuiltinMotion>& Builtins() {
  static const std::map<std::string, BuiltinMotion> m{
      {"sit-down", {6.0, SitDown}},
      {"walk", {6.6, Walk}},
      {"calib-hips", {17.0, [](double t, Pose6& q) { CalibHips(t, q, 0.0); }}},
      {"calib-knees", {13.0, [](double t, Pose6& q) { CalibKnees(t, q, 0.0); }}},
      {"calib-ankles", {13.0, [](double t, Pose6& q) { CalibAnkles(t, q, 0.0); }}},
      {"calib-all",
       {41.0,
        [](double t, Pose6& q) {
          // One second of reference posture, then hips (16 s), knees (12 s), ankles (12 s).
          if (t < 17.0) CalibHips(t, q, 0.0);
          else if (t < 29.0) CalibKnees(t, q, 16.0);
          else CalibAnkles(t, q, 28.0);
        }}},
  };
  return m;
}


}  // namespace

std::vector<std::string> BuiltinMotions() {
  std::vector<std::string> out;
  for (const auto& [name, m] : Builtins()) out.push_back(name);
  return out;
}

std::vector<std::string> MotionLabels(const Model& model) { return CoordinateLabels(model); }

std::vector<bool> MotionAngles(const Model& model) {
  std::vector<bool> out;
  for (const Coordinate& c : model.coordinates()) out.push_back(c.unit == CoordinateUnit::kRadian);
  return out;
}

MotionCurves SampleBuiltinMotion(const std::string& name, const Model& model, double rate_hz) {
  const auto it = Builtins().find(name);
  if (it == Builtins().end()) {
    throw InputError("unknown motion '" + name + "'; built-in motions: " + Join(BuiltinMotions()) +
                     ", or give a .mot file");
  }
  if (!(rate_hz > 0.0 && rate_hz <= 10000.0)) throw InputError("rate must be in (0, 10000] Hz");
  MotionCurves c;
  c.labels = MotionLabels(model);
  c.is_angle = MotionAngles(model);
  // Built-in motions use the lower-limb names with the model's root name for the pelvis.
  const std::string& root = model.segments()[model.root()].name;
  const auto n = static_cast<std::size_t>(std::floor(it->second.duration_s * rate_hz + 1e-9)) + 1;
  c.values.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(c.labels.size()));
  Pose6 q;
  for (std::size_t f = 0; f < n; ++f) {
    const double t = static_cast<double>(f) / rate_hz;
    c.time_s.push_back(t);
    q.clear();
    it->second.fn(t, q);
    for (std::size_t k = 0; k < c.labels.size(); ++k) {
      std::string key = c.labels[k];
      if (k < 6 && model.IsBallModel()) key = "Pelvis" + key.substr(root.size());
      const auto v = q.find(key);
      c.values(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(k)) = v == q.end() ? 0.0 : v->second;
    }
  }
  return c;
}

MotionCurves ReadMotion(const std::filesystem::path& path, const Model& model) {
  const io::NumericTable t = io::ReadSto(path);
  // The columns are the model's coordinates, or its clinical angles (truth.mot and
  // joint_angles.mot of the built-in models).
  const AngleColumns bryant = AngleColumnsFor(model, AngleConvention::kBryant);
  const AngleColumns clinical = AngleColumnsFor(model, AngleConvention::kClinical);
  const auto has = [](const AngleColumns& c, const std::string& l) { return std::find(c.labels.begin(), c.labels.end(), l) != c.labels.end(); };
  const bool is_clinical = std::any_of(t.labels.begin(), t.labels.end(), [&](const std::string& l) { return !has(bryant, l) && has(clinical, l); });
  const AngleColumns& cols = is_clinical ? clinical : bryant;
  Eigen::MatrixXd values = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(t.time_s.size()), static_cast<Eigen::Index>(cols.labels.size()));
  const double angle_scale = t.in_degrees || !t.HeaderValue("inDegrees") ? kRadPerDeg : 1.0;
  for (std::size_t k = 0; k < t.labels.size(); ++k) {
    const auto it = std::find(cols.labels.begin(), cols.labels.end(), t.labels[k]);
    if (it == cols.labels.end()) {
      const auto close = CloseMatches(t.labels[k], cols.labels);
      throw InputError::InFile(path.string(), "column '" + t.labels[k] + "' is not a coordinate of model '" + model.name() +
                                                  "'" + (close.empty() ? "" : "; did you mean " + Join(close, " or ") + "?"));
    }
    const auto col = it - cols.labels.begin();
    const double scale = cols.is_angle[static_cast<std::size_t>(col)] ? angle_scale : 1.0;
    values.col(col) = t.values.col(static_cast<Eigen::Index>(k)) * scale;
  }
  MotionCurves c;
  c.labels = MotionLabels(model);
  c.is_angle = MotionAngles(model);
  c.time_s = t.time_s;
  if (!is_clinical) {
    c.values = std::move(values);
    return c;
  }
  c.values.resize(values.rows(), static_cast<Eigen::Index>(c.labels.size()));
  for (Eigen::Index f = 0; f < values.rows(); ++f) {
    c.values.row(f) = CurvesRowFromState(model, StateFromAngleRow(model, cols, values.row(f).transpose())).transpose();
  }
  return c;
}

MotionCurves LoadMotion(const std::string& name, const Model& model, double rate_hz) {
  if (!std::filesystem::exists(name)) return SampleBuiltinMotion(name, model, rate_hz);
  MotionCurves in = ReadMotion(name, model);
  if (in.time_s.size() < 2) return in;
  // Resample linearly at rate_hz over the file's time span.
  const std::vector<ResampleStep> steps = UniformResampling(in.time_s, rate_hz);
  MotionCurves out;
  out.labels = in.labels;
  out.is_angle = in.is_angle;
  out.values.resize(static_cast<Eigen::Index>(steps.size()), in.values.cols());
  for (std::size_t f = 0; f < steps.size(); ++f) {
    const auto [t, i, a] = steps[f];
    out.time_s.push_back(t);
    out.values.row(static_cast<Eigen::Index>(f)) =
        (1.0 - a) * in.values.row(static_cast<Eigen::Index>(i)) + a * in.values.row(static_cast<Eigen::Index>(i + 1));
  }
  return out;
}

State StateFromCurves(const Model& model, const MotionCurves& c, std::size_t frame) {
  return StateFromCoordinateRow(model, c.values.row(static_cast<Eigen::Index>(frame)).transpose());
}

Eigen::VectorXd CurvesRowFromState(const Model& model, const State& state) { return CoordinateRow(model, state); }

io::NumericTable ToMotTable(const MotionCurves& c, const std::string& name) {
  io::NumericTable t;
  t.name = name;
  t.in_degrees = true;
  t.labels = c.labels;
  t.time_s = c.time_s;
  t.values = c.values;
  for (Eigen::Index k = 0; k < t.values.cols(); ++k) {
    const bool angle = c.is_angle.empty() ? k >= 3 : c.is_angle[static_cast<std::size_t>(k)];
    if (angle) t.values.col(k) *= kDegPerRad;
  }
  return t;
}

}  // namespace kinefit
