#include "kinefit/ik/checks.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "kinefit/common/error.h"
#include "kinefit/kinematics/forward_kinematics.h"

namespace kinefit {

namespace {

// At most this many frames, evenly spread, are looked at: the checks need the trial's
// typical posture, not every frame.
constexpr std::size_t kMaxCheckedFrames = 200;

std::vector<std::size_t> CheckedFrames(std::size_t num_frames) {
  std::vector<std::size_t> out;
  const std::size_t step = CheckedFrameStride(num_frames);
  for (std::size_t f = 0; f < num_frames; f += step) out.push_back(f);
  return out;
}

// The model's sensor positions in its reference posture (zero where not a position).
std::vector<Vec3> ReferencePositions(const Model& model) {
  KinematicsData kd(model);
  CalcForwardKinematics(model, State::Reference(model), kd);
  std::vector<Vec3> p(model.sensors().size(), Vec3::Zero());
  for (std::size_t s = 0; s < p.size(); ++s) p[s] = SensorPose(model, kd, static_cast<int>(s)).p;
  return p;
}

bool HasPosition(const Model& model, const Measurements& m, std::size_t f, std::size_t s) {
  return MeasuresPosition(model.sensors()[s].kind) && m.at(f, s).valid();
}

double RmsSpread(const std::vector<Vec3>& points) {
  Vec3 c = Vec3::Zero();
  for (const Vec3& p : points) c += p;
  c /= static_cast<double>(points.size());
  double sum = 0.0;
  for (const Vec3& p : points) sum += (p - c).squaredNorm();
  return std::sqrt(sum / static_cast<double>(points.size()));
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// What a scale error of about `ratio` (data / model) usually is.
std::string LikelyUnits(double ratio) {
  struct Case { double ratio; const char* says; };
  static constexpr Case kCases[] = {
      {1e3, "the numbers look like millimetres read as metres"},
      {1e2, "the numbers look like centimetres read as metres"},
      {1e1, "the numbers look like millimetres read as centimetres"},
      {1e-1, "the numbers look like centimetres read as millimetres"},
      {1e-2, "the numbers look like metres read as centimetres"},
      {1e-3, "units look like metres: the numbers look like metres read as millimetres"},
  };
  const Case* best = &kCases[0];
  for (const Case& c : kCases) {
    if (std::abs(std::log10(ratio / c.ratio)) < std::abs(std::log10(ratio / best->ratio))) best = &c;
  }
  return best->says;
}

}  // namespace

std::size_t CheckedFrameStride(std::size_t num_frames) { return std::max<std::size_t>(1, num_frames / kMaxCheckedFrames); }

double MarkerSpreadRatio(const Model& model, const Measurements& m) {
  const std::vector<Vec3> reference = ReferencePositions(model);
  std::vector<double> ratios;
  std::vector<Vec3> measured, modelled;
  for (std::size_t f : CheckedFrames(m.num_frames())) {
    measured.clear();
    modelled.clear();
    for (std::size_t s = 0; s < m.num_sensors(); ++s) {
      if (!HasPosition(model, m, f, s)) continue;
      measured.push_back(m.at(f, s).p_world);
      modelled.push_back(reference[s]);
    }
    if (measured.size() < 3) continue;
    const double model_spread = RmsSpread(modelled);
    if (model_spread > 1e-6) ratios.push_back(RmsSpread(measured) / model_spread);
  }
  return Median(std::move(ratios));
}

void CheckUnits(const Model& model, const Measurements& m) {
  const double ratio = MarkerSpreadRatio(model, m);
  if (ratio == 0.0 || (ratio >= 1.0 / 3.0 && ratio <= 3.0)) return;
  throw InputError(fmt::format(
      "the measured markers are spread {:.3g} times as wide as model '{}' places them: {}. Correct the units of the "
      "measurement file (TRC: the Units field of the header's third line; C3D: the POINT:UNITS parameter) and run again",
      ratio, model.name(), LikelyUnits(ratio)));
}

Vec3 MeasuredUpDirection(const Model& model, const Measurements& m, Vec3* reference_up) {
  const std::vector<Vec3> reference = ReferencePositions(model);
  double lowest = INFINITY, highest = -INFINITY;
  for (std::size_t s = 0; s < m.num_sensors(); ++s) {
    if (!MeasuresPosition(model.sensors()[s].kind)) continue;
    lowest = std::min(lowest, reference[s].z());
    highest = std::max(highest, reference[s].z());
  }
  if (reference_up) *reference_up = Vec3::Zero();
  if (!(highest > lowest)) return Vec3::Zero();
  // Feet: the lowest quarter of the reference heights; top: the root segment's sensors.
  const double foot_below = lowest + 0.25 * (highest - lowest);
  // Unit vector from the mean foot sensor to the mean root sensor among `present`.
  auto feet_to_root = [&](auto&& present, auto&& position) -> Vec3 {
    Vec3 top = Vec3::Zero(), bottom = Vec3::Zero();
    int n_top = 0, n_bottom = 0;
    for (std::size_t s = 0; s < m.num_sensors(); ++s) {
      if (!MeasuresPosition(model.sensors()[s].kind) || !present(s)) continue;
      if (model.sensors()[s].segment == 0) {
        top += position(s);
        ++n_top;
      } else if (reference[s].z() <= foot_below) {
        bottom += position(s);
        ++n_bottom;
      }
    }
    const Vec3 d = n_top && n_bottom ? Vec3(top / n_top - bottom / n_bottom) : Vec3::Zero();
    return d.norm() > 1e-9 ? Vec3(d.normalized()) : Vec3::Zero();
  };
  if (reference_up) *reference_up = feet_to_root([](std::size_t) { return true; }, [&](std::size_t s) { return reference[s]; });
  Vec3 sum = Vec3::Zero();
  for (std::size_t f : CheckedFrames(m.num_frames())) {
    sum += feet_to_root([&](std::size_t s) { return m.at(f, s).valid(); }, [&](std::size_t s) { return m.at(f, s).p_world; });
  }
  return sum.norm() > 1e-9 ? Vec3(sum.normalized()) : Vec3::Zero();
}

std::string CheckUpAxis(const Model& model, const Measurements& m) {
  Vec3 reference_up;
  const Vec3 up = MeasuredUpDirection(model, m, &reference_up);
  // Models not upright in their reference posture (a test chain) say nothing of the up axis.
  const double cos45 = std::cos(M_PI / 4.0);
  if (up.isZero() || reference_up.z() < cos45 || up.z() >= cos45) return {};
  int axis = 0;
  up.cwiseAbs().maxCoeff(&axis);
  const std::string along = fmt::format("{}{}", up[axis] < 0 ? "-" : "+", "xyz"[axis]);
  if (axis == 2) {
    return "the subject is upside down: the pelvis markers are below the foot markers (up, feet to pelvis, is world " +
           along + "). A sensor map for z-down data on z-up data does this: use the map without data_frame (e.g. "
           "plugin-gait instead of plugin-gait-z-down); the joint angles are not those of an upright subject";
  }
  return "the subject lies along world " + along + ", not upright along +z (feet to pelvis " +
         fmt::format("{:.0f}", std::acos(std::clamp(up.z(), -1.0, 1.0)) * 180.0 / M_PI) +
         "° from vertical): the data's up axis looks like " + along + ". Give the sensor map data_frame: {up: " + along +
         "} (docs/formats.md), or use a map that has it (gait2354 for OpenSim's y-up files)";
}

std::vector<std::string> CheckSolveQuality(const Model& model, const TrackingStats& st, const TrackingOptions& options,
                                           double sigma_factor) {
  std::vector<std::string> out;
  const std::size_t nf = st.frames;
  if (nf == 0) return out;
  const auto capped = static_cast<std::size_t>(st.capped);
  if (!options.realtime && 2 * capped > nf) {
    out.push_back(fmt::format("{} of {} frames stopped at the solver's iteration limit without settling: the data do not "
                              "fit the model (wrong units, up axis, labels or sensor set?); the angles are unreliable",
                              capped, nf));
  }
  std::vector<double> sigmas;
  for (std::size_t s = 0; s < model.sensors().size(); ++s) {
    if (!MeasuresPosition(model.sensors()[s].kind)) continue;
    const auto& given = options.lm.position_sigma_m;
    sigmas.push_back(s < given.size() && given[s] > 0.0 ? given[s] : options.lm.default_position_sigma_m);
  }
  const double sigma = Median(sigmas);
  const std::size_t n = st.position_samples;
  const double sum = st.position_error_sum_m;
  if (n > 0 && sigma > 0.0 && sum / static_cast<double>(n) > sigma_factor * sigma) {
    out.push_back(fmt::format("the mean marker error is {:.1f} mm, {:.0f} times the sensors' expected noise (σ = {:.1f} mm): "
                              "the model does not fit these data (calibrate the subject, check labels and sensor "
                              "placement, or give the real noise with --weights)",
                              sum / static_cast<double>(n) * 1e3, sum / static_cast<double>(n) / sigma, sigma * 1e3));
  }
  return out;
}

std::vector<std::string> CheckSolveQuality(const Model& model, const TrackingResult& r, const TrackingOptions& options,
                                           double sigma_factor) {
  return CheckSolveQuality(model, StatsOf(r), options, sigma_factor);
}

}  // namespace kinefit
