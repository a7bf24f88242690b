#include "kinefit/ik/tracker.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "kinefit/common/error.h"
#include "kinefit/ik/checks.h"
#include "kinefit/kinematics/observability.h"
#include "kinefit/math/so3.h"
#include "kinefit/math/units.h"

namespace kinefit {

void MedianHistogram::Add(double v) {
  const double i = v > kLo ? std::floor(std::log(v / kLo) / std::log(kRatio)) : 0.0;
  ++bins_[static_cast<std::size_t>(std::clamp(i, 0.0, static_cast<double>(kBins - 1)))];
  ++n_;
}

double MedianHistogram::Median() const {
  if (n_ == 0) return 0.0;
  const std::uint64_t rank = n_ / 2;  // the exact median's rank (sorted[n / 2])
  std::uint64_t below = 0;
  for (int i = 0; i < kBins; ++i) {
    below += bins_[static_cast<std::size_t>(i)];
    if (below > rank) return kLo * std::pow(kRatio, i + 0.5);
  }
  return kLo * std::pow(kRatio, kBins - 0.5);
}

void TrackingStats::Reset(std::size_t num_sensors) {
  *this = TrackingStats();
  sensors.assign(num_sensors, SensorStats());
}

void TrackingStats::Add(const FrameResult& f, std::span<const double> position_error_m,
                        std::span<const double> orientation_error_rad, std::span<const std::uint8_t> downweighted) {
  ++frames;
  failed += f.failed;
  poor += f.poor;
  reinitialised += f.reinitialised;
  underdetermined += f.underdetermined;
  budget_missed += !f.met_budget;
  capped += f.report.termination == Termination::kMaxIterations;
  iterations_sum += f.report.iterations;
  iterations_max = std::max(iterations_max, f.report.iterations);
  solve_us_sum += f.solve_us;
  solve_us.Add(f.solve_us);
  for (std::size_t s = 0; s < sensors.size(); ++s) {
    SensorStats& st = sensors[s];
    if (const double e = position_error_m[s]; e >= 0.0) {
      st.mean_m += e;
      st.max_m = std::max(st.max_m, e);
      ++st.n_pos;
      position_error_sum_m += e;
      ++position_samples;
    }
    if (const double o = orientation_error_rad[s]; o >= 0.0) {
      st.mean_deg += o * kDegPerRad;
      st.max_deg = std::max(st.max_deg, o * kDegPerRad);
      ++st.n_rot;
    }
    st.downweighted += downweighted[s] != 0;
  }
}

void TrackingStats::Finish() {
  for (SensorStats& st : sensors) {
    if (st.n_pos) st.mean_m /= st.n_pos;
    if (st.n_rot) st.mean_deg /= st.n_rot;
  }
}

TrackingStats StatsOf(const TrackingResult& r) {
  TrackingStats stats;
  const auto ns = static_cast<std::size_t>(r.position_error_m.cols());
  stats.Reset(ns);
  std::vector<double> pos(ns), rot(ns);
  std::vector<std::uint8_t> down(ns);
  for (std::size_t f = 0; f < r.frames.size(); ++f) {
    for (std::size_t s = 0; s < ns; ++s) {
      const auto fi = static_cast<Eigen::Index>(f), si = static_cast<Eigen::Index>(s);
      pos[s] = r.position_error_m(fi, si);
      const bool has_rot = fi < r.orientation_error_rad.rows() && si < r.orientation_error_rad.cols();
      rot[s] = has_rot ? r.orientation_error_rad(fi, si) : -1.0;
      down[s] = f < r.downweighted.size() && s < r.downweighted[f].size() && r.downweighted[f][s];
    }
    stats.Add(r.frames[f], pos, rot, down);
  }
  stats.Finish();
  return stats;
}

namespace {

bool StateIsFinite(const State& s) {
  if (!s.q.allFinite() || !s.R_root.allFinite()) return false;
  for (const Mat3& R : s.R_jointP_jointC) {
    if (!R.allFinite()) return false;
  }
  return true;
}

// The largest joint rotation between two postures: rotation matrices by their relative
// angle, angular coordinates by their change.
double MaxJointTurn_rad(const Model& model, const State& a, const State& b) {
  double worst = LogSO3(a.R_root.transpose() * b.R_root).norm();
  for (const Coordinate& c : model.coordinates()) {
    if (!c.derived && c.unit == CoordinateUnit::kRadian) worst = std::max(worst, std::abs(a.q[c.q_index] - b.q[c.q_index]));
  }
  for (std::size_t j = 0; j < a.R_jointP_jointC.size(); ++j) {
    worst = std::max(worst, LogSO3(a.R_jointP_jointC[j].transpose() * b.R_jointP_jointC[j]).norm());
  }
  return worst;
}

}  // namespace

void Tracker::Initialize(const Model& model, const TrackingOptions& options) {
  options.Validate();
  model_ = &model;
  options_ = options;
  solver_ = MakeSolver(model, options);
  const std::size_t ns = model.sensors().size(), nseg = model.segments().size();
  samples_.assign(ns, Sample{0.0, Vec3::Zero(), Mat3::Identity()});
  held_ = samples_;
  X_.assign(nseg, Pose());
  X_candidate_.assign(nseg, Pose());
  kd_ = std::make_unique<KinematicsData>(model);
  state_ = previous_ = candidate_ = State::Reference(model);
  previous_time_s_ = compute_s_ = 0.0;
  frame_ = FrameResult();
  pos_err_.assign(ns, -1.0);
  rot_err_.assign(ns, -1.0);
  down_.assign(ns, 0);
  observable_cache_.clear();
  key_.assign(ns + model.locks().size(), false);
  stats_.Reset(ns);
  warnings_.clear();
  doubts_ = 0;
}

void Tracker::Warn(std::string warning, bool doubt) {
  warnings_.push_back(std::move(warning));
  doubts_ += doubt;
}

// Whether this frame's sensor pattern leaves a segment undetermined (dropouts). The answer
// depends on which sensors are present and which locks are on at that time, so both make
// the cache key; a trial has few patterns.
bool Tracker::Underdetermined(double t, std::span<const Sample> samples) {
  const std::size_t ns = samples.size();
  for (std::size_t s = 0; s < ns; ++s) key_[s] = samples[s].valid();
  for (std::size_t l = 0; l < model_->locks().size(); ++l) {
    key_[ns + l] = t >= model_->locks()[l].t_begin_s && t <= model_->locks()[l].t_end_s;
  }
  auto it = observable_cache_.find(key_);
  if (it == observable_cache_.end()) {
    const std::vector<bool> present(key_.begin(), key_.begin() + static_cast<std::ptrdiff_t>(ns));
    it = observable_cache_.emplace(key_, !CheckObservability(*model_, present, t).AllObservable()).first;
  }
  return it->second;
}

const FrameResult& Tracker::Step(const TrackerFrame& frame) {
  const Model& model = *model_;
  const std::size_t ns = samples_.size();
  if (frame.samples.size() != ns) {
    throw Error(fmt::format("internal error: a tracker frame has {} samples, the model {} sensors", frame.samples.size(), ns));
  }
  const bool first = stats_.frames == 0;
  if (first) {
    // Initial posture from the first frame's sensors, then assembled by the solver with
    // the iteration cap lifted (a cold start, like Simbody's assemble before track).
    state_ = AssembleInitialPosture(model, options_, {frame.time_s, frame.samples});
    solver_->Reset(state_);
    std::copy(frame.samples.begin(), frame.samples.end(), held_.begin());
  }
  const auto step_start = std::chrono::steady_clock::now();
  for (std::size_t s = 0; s < ns; ++s) {
    const Sample& x = frame.samples[s];
    if (x.valid()) {
      samples_[s] = x;
      held_[s] = x;
    } else if (options_.dropout_policy == DropoutPolicy::kHold && held_[s].valid()) {
      samples_[s] = held_[s];
      samples_[s].quality = options_.hold_quality;
    } else {
      samples_[s] = x;
    }
  }
  const FrameTargets targets{frame.time_s, samples_};
  FrameResult& fr = frame_;
  fr = FrameResult();
  fr.time_s = frame.time_s;
  fr.underdetermined = Underdetermined(frame.time_s, frame.samples);
  fr.gap_filled = frame.gap_filled;
  previous_ = state_;
  const auto t0 = std::chrono::steady_clock::now();
  fr.report = solver_->Solve(targets, state_, X_);
  const double dt = first ? 0.0 : frame.time_s - previous_time_s_;
  const double max_turn_per_frame = options_.reinit_joint_speed_deg_s * kRadPerDeg;
  const bool jumped = !first && MaxJointTurn_rad(model, previous_, state_) > max_turn_per_frame * dt;
  const bool bad = fr.report.termination == Termination::kFailed || !StateIsFinite(state_) ||
                   fr.report.max_position_error_m > options_.reinit_error_m || jumped;
  if (bad) {
    // Re-initialise from the sensors (rare: allocation here is acceptable) and keep
    // whichever solution fits better.
    candidate_ = InitialPostureFromSensors(model, samples_, previous_);
    solver_->Reset(candidate_);
    const FrameReport retry = solver_->Solve(targets, candidate_, X_candidate_);
    const bool retry_ok = retry.termination != Termination::kFailed && StateIsFinite(candidate_);
    const bool first_ok = fr.report.termination != Termination::kFailed && StateIsFinite(state_);
    if (retry_ok && (!first_ok || retry.cost < fr.report.cost || jumped)) {
      state_ = candidate_;
      fr.report = retry;
      std::copy(X_candidate_.begin(), X_candidate_.end(), X_.begin());
      fr.reinitialised = true;
    } else if (!first_ok) {
      state_ = previous_;
      CalcForwardKinematics(model, state_, *kd_);
      std::copy(kd_->X_world_segment.begin(), kd_->X_world_segment.end(), X_.begin());
      fr.failed = true;
    }
    solver_->Reset(state_);
  }
  // What re-initialisation could not repair is flagged, never passed off as a result.
  fr.poor = !fr.failed && fr.report.max_position_error_m > options_.reinit_error_m;
  fr.solve_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  fr.met_budget = !options_.realtime || fr.solve_us <= options_.realtime_budget_us;
  // Errors of the pose the solver reports (its segment poses), against the frame's own
  // samples (not the held ones).
  const auto weights = solver_->SensorRobustWeights();
  for (std::size_t s = 0; s < ns; ++s) {
    pos_err_[s] = rot_err_[s] = -1.0;
    down_[s] = 0;
    const Sample& x = frame.samples[s];
    if (!x.valid()) continue;
    const Sensor& sensor = model.sensors()[s];
    const Pose Xs_s = X_[sensor.segment] * sensor.X_segment_sensor;
    if (MeasuresPosition(sensor.kind)) pos_err_[s] = (Xs_s.p - x.p_world).norm();
    if (MeasuresOrientation(sensor.kind)) rot_err_[s] = LogSO3(x.R_world.transpose() * Xs_s.R).norm();
    if (!weights.empty() && weights[s] < 0.5) down_[s] = 1;
  }
  stats_.Add(fr, pos_err_, rot_err_, down_);
  previous_time_s_ = frame.time_s;
  compute_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - step_start).count();
  return fr;
}

TrackingSummary Tracker::Finish() {
  TrackingSummary out;
  out.solver = std::string(solver_->name());
  out.compute_s = compute_s_;
  stats_.Finish();
  const TrackingStats& st = stats_;
  if (st.failed + st.poor > 0) {
    Warn(fmt::format("{} frames failed and {} fit their data poorly (a sensor error > {:g} mm even after "
                     "re-initialisation; flagged in frames.csv): check those sensors' data, labels and placement",
                     st.failed, st.poor, options_.reinit_error_m * 1e3),
         false);
  }
  for (std::string& w : CheckSolveQuality(*model_, st, options_)) Warn(std::move(w), true);
  if (st.underdetermined > 0) {
    // The prior acts only where samples are missing; a DOF that no sensor of the set ever
    // observes (e.g. the root position with orientation sensors alone) gets no
    // information at all and stays where the initial posture put it.
    Warn(fmt::format("{} frames had a segment without enough sensors (flagged in frames.csv): where samples were missing "
                     "a constant-velocity prior held it; DOF that no sensor observes stay where the initial posture put "
                     "them",
                     st.underdetermined),
         false);
  }
  out.stats = std::move(stats_);
  out.warnings = std::move(warnings_);
  out.doubts = doubts_;
  stats_.Reset(samples_.size());
  warnings_.clear();
  doubts_ = 0;
  return out;
}

}  // namespace kinefit
