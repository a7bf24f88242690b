#include "kinefit/ik/tracking.h"

#include <fmt/format.h>

#include <cmath>

#include "kinefit/common/error.h"
#include "kinefit/common/text.h"
#include "kinefit/ik/checks.h"
#include "kinefit/ik/tracker.h"
#include "kinefit/ik/trial_stream.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/kinematics/observability.h"
#include "kinefit/math/resample.h"
#include "kinefit/math/rigid_fit.h"
#include "kinefit/math/so3.h"
#include "kinefit/math/units.h"
#include "kinefit/motion/map_sensors.h"


namespace kinefit {

void TrackingOptions::Validate() const {
  if (rate_hz < 0.0 || !std::isfinite(rate_hz) || rate_hz > kMaxRate_hz) {
    throw InputError(fmt::format("--rate must be a positive number of Hz up to {:g} (motion capture records at most a "
                                 "few kHz), got {:g}", kMaxRate_hz, rate_hz));
  }
  if (!(hold_quality > 0.0 && hold_quality <= 1.0)) throw InputError("hold quality must be in (0, 1]");
  if (max_gap_fill_s < 0.0) throw InputError("the maximum gap to fill must be >= 0 s");
  if (!(gap_fill_quality > 0.0 && gap_fill_quality <= 1.0)) throw InputError("gap-fill quality must be in (0, 1]");
  if (realtime && (realtime_max_iterations < 1 || !(realtime_budget_us > 0.0))) {
    throw InputError("real-time mode needs at least 1 iteration and a positive time budget");
  }
  if (!(reinit_error_m > 0.0) || !(reinit_joint_speed_deg_s > 0.0)) throw InputError("re-initialisation thresholds must be positive");
}

namespace {

// FillGaps over the whole trial: the streamed filler, fed every frame (one implementation).
void FillGaps(Measurements& m, double max_gap_s, double quality, std::vector<bool>& filled) {
  GapFiller filler;
  filler.Reset(m.num_sensors(), max_gap_s, quality);
  const std::size_t ns = m.num_sensors();
  std::size_t out = 0;
  std::vector<Sample> samples;
  auto take = [&] {
    double t = 0.0;
    bool f = false;
    while (filler.Pop(t, samples, f)) {
      std::copy(samples.begin(), samples.end(), m.samples.begin() + static_cast<std::ptrdiff_t>(out * ns));
      filled[out++] = f;
    }
  };
  for (std::size_t f = 0; f < m.num_frames(); ++f) {
    filler.Push(m.time_s[f], std::span<const Sample>(m.samples.data() + f * ns, ns));
    take();
  }
  filler.Close();
  take();
}

// `in` (at least 2 frames) on the clock of `steps`. Samples interpolate only between two
// valid ones; a new time on an old frame takes that frame's sample as it is.
Measurements Resample(const Measurements& in, const std::vector<ResampleStep>& steps) {
  Measurements out;
  out.sensor_names = in.sensor_names;
  out.kinds = in.kinds;
  out.time_s.resize(steps.size());
  out.samples.resize(steps.size() * in.num_sensors());
  for (std::size_t f = 0; f < steps.size(); ++f) {
    const auto [t, i, u] = steps[f];
    out.time_s[f] = t;
    for (std::size_t s = 0; s < in.num_sensors(); ++s) {
      const Sample& a = in.at(i, s);
      const Sample& b = in.at(i + 1, s);
      if (u < 1e-9) out.at(f, s) = a;
      else if (u > 1.0 - 1e-9) out.at(f, s) = b;
      else if (a.valid() && b.valid()) out.at(f, s) = InterpolateSamples(a, b, u);
      else out.at(f, s) = Sample{0.0, a.p_world, a.R_world};
    }
  }
  return out;
}

}  // namespace

std::string NoDataWarning(const std::string& sensor) {
  return "sensor '" + sensor + "' has no data: treated as missing in every frame";
}

Measurements MapToModel(const Model& model, const Measurements& data) {
  std::vector<std::string> unknown;
  Measurements m = MapSensors(model, data, &unknown);
  if (!unknown.empty()) {
    const auto close = CloseMatches(unknown.front(), m.sensor_names);
    throw InputError("the data's sensor '" + unknown.front() + "' is not a sensor of model '" + model.name() + "'" +
                     (close.empty() ? "; the model's sensors: " + Join(m.sensor_names)
                                    : "; did you mean " + Join(close, " or ") + "?") +
                     " (give the model's sensor set with --sensors, or a sensor map)");
  }
  return m;
}

Measurements PrepareMeasurements(const Model& model, const Measurements& data, const TrackingOptions& options,
                                 std::vector<std::string>* warnings, std::vector<bool>* gap_filled_frames) {
  if (data.num_frames() == 0) throw InputError("the measurements hold no frames");
  Measurements m = MapToModel(model, data);
  for (std::size_t s = 0; s < m.num_sensors(); ++s) {
    bool any = false;
    for (std::size_t f = 0; f < m.num_frames() && !any; ++f) any = m.at(f, s).valid();
    // A column without a single sample is the same as no column (an empty TRC marker).
    if (!any && warnings) warnings->push_back(NoDataWarning(m.sensor_names[s]));
  }
  std::vector<bool> filled(m.num_frames(), false);
  if (options.max_gap_fill_s > 0.0) FillGaps(m, options.max_gap_fill_s, options.gap_fill_quality, filled);
  if (options.rate_hz > 0.0 && m.num_frames() >= 2 && std::abs(options.rate_hz - m.rate_hz()) > 1e-6 * options.rate_hz) {
    const std::vector<ResampleStep> steps = UniformResampling(m.time_s, options.rate_hz);
    Measurements r = Resample(m, steps);
    std::vector<bool> rf(r.num_frames(), false);
    for (std::size_t f = 0; f < r.num_frames(); ++f) rf[f] = filled[steps[f].frame] || filled[steps[f].frame + 1];
    m = std::move(r);
    filled = std::move(rf);
  }
  if (gap_filled_frames) *gap_filled_frames = filled;
  return m;
}

State InitialPostureFromSensors(const Model& model, std::span<const Sample> samples, const State& fallback) {
  State state = fallback;
  KinematicsData kd(model);
  CalcForwardKinematics(model, fallback, kd);
  std::vector<Pose> X(model.segments().size());

  // A segment's world rotation from its own sensors, given a known world point
  // (`anchor`, its joint centre; none for the root). Returns false if they do not fix it.
  auto fit_segment = [&](int seg, const Vec3* anchor_local, const Vec3* anchor_world, Pose& out) {
    std::vector<Vec3> local, world;
    if (anchor_local) {
      local.push_back(*anchor_local);
      world.push_back(*anchor_world);
    }
    for (int s : model.SensorsOn(seg)) {
      const Sample& x = samples[s];
      if (!x.valid()) continue;
      const Sensor& sensor = model.sensors()[s];
      if (MeasuresOrientation(sensor.kind)) {
        out.R = x.R_world * sensor.X_segment_sensor.R.transpose();
        if (MeasuresPosition(sensor.kind)) out.p = x.p_world - out.R * sensor.X_segment_sensor.p;
        else if (anchor_local) out.p = *anchor_world - out.R * *anchor_local;
        else out.p = kd.X_world_segment[0].p;
        return true;
      }
      local.push_back(sensor.X_segment_sensor.p);
      world.push_back(x.p_world);
    }
    if (local.size() >= 3) {
      try {
        out = FitRigid(local, world, {}, 1e-4).X_world_local;
        return true;
      } catch (const InputError&) {
      }
    }
    if (local.size() == 2 && anchor_local) {
      // One marker besides the joint: turn the fallback orientation the least amount
      // that points the joint→marker direction at the measured marker.
      const Mat3 R0 = kd.X_world_segment[seg].R;
      const Vec3 a = (R0 * (local[1] - local[0])).normalized();
      const Vec3 b = (world[1] - world[0]).normalized();
      const Vec3 axis = a.cross(b);
      const double angle = std::atan2(axis.norm(), a.dot(b));
      out.R = (axis.norm() > 1e-12 ? ExpSO3(axis.normalized() * angle) : Mat3::Identity()) * R0;
      out.p = world[0] - out.R * local[0];
      return true;
    }
    return false;
  };

  Pose root = kd.X_world_segment[0];
  if (fit_segment(0, nullptr, nullptr, root)) SetRootPose(model, root, state);
  X[0] = RootPose(model, state);
  // Each segment from its joint centre (where the fallback's joint transform puts it) and
  // its own sensors; the joint's coordinates are then fitted to the relative pose.
  for (std::size_t j = 0; j < model.joints().size(); ++j) {
    const Joint& joint = model.joints()[j];
    const int ji = static_cast<int>(j);
    const Pose X_world_jointP = X[joint.parent] * joint.X_parent_jointP;
    const Vec3 centre_world = (X_world_jointP * JointTransform(model, state, ji)).p;
    Pose child;
    if (fit_segment(joint.child, &joint.X_child_jointC.p, &centre_world, child)) {
      const Pose target = X_world_jointP.Inverse() * child * joint.X_child_jointC;
      FitJointTransform(model, ji, {Orthonormalize(target.R), target.p}, state);
    }
    X[joint.child] = X_world_jointP * JointTransform(model, state, ji) * joint.X_jointC_child;
  }
  EnforceCouplers(model, state);
  return state;
}

State AssembleInitialPosture(const Model& model, const TrackingOptions& options, const FrameTargets& first) {
  State state = InitialPostureFromSensors(model, first.samples, State::Reference(model));
  LmOptions assemble = options.lm;
  assemble.max_iterations = 500;
  assemble.time_budget_us = 0.0;
  LmSolver assembler(model, assemble);
  std::vector<Pose> X(model.segments().size());
  assembler.Solve(first, state, X);
  return state;
}

std::unique_ptr<FrameSolver> MakeSolver(const Model& model, const TrackingOptions& options) {
  LmOptions lm = options.lm;
  if (options.realtime) {
    lm.max_iterations = options.realtime_max_iterations;
    lm.time_budget_us = options.realtime_budget_us;
  }
  switch (options.solver) {
    case SolverKind::kLevenbergMarquardt: return std::make_unique<LmSolver>(model, lm);
    case SolverKind::kPenalty:
#ifdef KINEFIT_HAS_PENALTY
      return std::make_unique<PenaltySolver>(model, options.penalty);
#else
      throw InputError("this build of kinefit has no penalty solver");
#endif
  }
  throw InputError("unknown solver");
}

namespace {
// Observability with every sensor the data ever provide.
void CheckObservable(const Model& model, const std::vector<bool>& ever, double t0_s, const TrackingOptions& options,
                     Tracker& tracker) {
  const ObservabilityReport obs = CheckObservability(model, ever, t0_s);
  if (!obs.AllObservable()) {
    std::string msg = "the sensors leave " + std::to_string(obs.num_dof - obs.rank) + " DOF of model '" + model.name() +
                      "' undetermined:";
    for (const auto& u : obs.unobserved) msg += "\n  " + u.message;
    if (!options.allow_underdetermined) {
      throw InputError(msg + "\nadd the locks named above, or accept it with --allow-underdetermined");
    }
    tracker.Warn(std::move(msg), false);
  }
}
}  // namespace

void CheckTrackable(const Model& model, const Measurements& m, const TrackingOptions& options, Tracker& tracker) {
  CheckUnits(model, m);
  if (std::string up = CheckUpAxis(model, m); !up.empty()) tracker.Warn(std::move(up), true);
  const std::size_t ns = m.num_sensors();
  std::vector<bool> ever(ns, false);
  for (std::size_t f = 0; f < m.num_frames(); ++f) {
    for (std::size_t s = 0; s < ns; ++s) ever[s] = ever[s] || m.at(f, s).valid();
  }
  CheckObservable(model, ever, m.time_s.front(), options, tracker);
}

void CheckTrackable(const Model& model, const ScannedTrial& trial, const TrackingOptions& options, Tracker& tracker) {
  // trial.checked holds exactly the frames the checks pick from the whole trial.
  CheckUnits(model, trial.checked);
  if (std::string up = CheckUpAxis(model, trial.checked); !up.empty()) tracker.Warn(std::move(up), true);
  CheckObservable(model, trial.ever, trial.first_time_s, options, tracker);
}

namespace {
void CopySummary(TrackingSummary summary, TrackingResult& result) {
  result.solver = std::move(summary.solver);
  result.warnings = std::move(summary.warnings);
  result.doubts = summary.doubts;
  result.compute_s = summary.compute_s;
  result.failed_frames = summary.stats.failed;
  result.reinitialised_frames = summary.stats.reinitialised;
  result.underdetermined_frames = summary.stats.underdetermined;
  result.poor_frames = summary.stats.poor;
}
}  // namespace

Measurements StartTracking(const Model& model, const Measurements& data, const TrackingOptions& options, Tracker& tracker,
                           std::vector<bool>& gap_filled) {
  options.Validate();
  std::vector<std::string> warnings;
  Measurements m = PrepareMeasurements(model, data, options, &warnings, &gap_filled);
  tracker.Initialize(model, options);
  for (std::string& w : warnings) tracker.Warn(std::move(w), false);
  CheckTrackable(model, m, options, tracker);
  return m;
}

void StartTracking(const Model& model, const ScannedTrial& trial, const TrackingOptions& options, Tracker& tracker) {
  options.Validate();
  tracker.Initialize(model, options);
  for (const std::string& w : trial.warnings) tracker.Warn(w, false);
  CheckTrackable(model, trial, options, tracker);
}

TrackingResult Track(const Model& model, const Measurements& data, const TrackingOptions& options) {
  Tracker tracker;
  std::vector<bool> gap_filled;
  const Measurements m = StartTracking(model, data, options, tracker, gap_filled);
  const std::size_t nf = m.num_frames(), ns = m.num_sensors();

  TrackingResult result;
  result.time_s = m.time_s;
  result.states.assign(nf, State::Reference(model));
  result.X_world_segment.assign(nf, std::vector<Pose>(model.segments().size()));
  result.frames.resize(nf);
  result.position_error_m = Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(nf), static_cast<Eigen::Index>(ns), -1.0);
  result.orientation_error_rad = result.position_error_m;
  result.downweighted.assign(nf, std::vector<bool>(ns, false));
  for (std::size_t f = 0; f < nf; ++f) {
    result.frames[f] = tracker.Step({m.time_s[f], std::span<const Sample>(&m.samples[f * ns], ns), gap_filled[f]});
    result.states[f] = tracker.state();
    std::copy(tracker.X_world_segment().begin(), tracker.X_world_segment().end(), result.X_world_segment[f].begin());
    const auto fi = static_cast<Eigen::Index>(f);
    for (std::size_t s = 0; s < ns; ++s) {
      const auto si = static_cast<Eigen::Index>(s);
      result.position_error_m(fi, si) = tracker.position_error_m()[s];
      result.orientation_error_rad(fi, si) = tracker.orientation_error_rad()[s];
      result.downweighted[f][s] = tracker.downweighted()[s] != 0;
    }
  }
  CopySummary(tracker.Finish(), result);
  return result;
}

}  // namespace kinefit
