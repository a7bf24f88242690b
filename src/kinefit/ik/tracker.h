// The streaming tracker: one frame in, one frame out, in memory that does not grow with
// the trial (docs/tracking.md, "Streaming"). Track() (ik/tracking.h) is a loop over it;
// the CLI's sinks (results/sinks.h) write each frame as it comes.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "kinefit/ik/tracking.h"
#include "kinefit/kinematics/forward_kinematics.h"

namespace kinefit {

// The median of a positive quantity (the solve time, µs) from a histogram of fixed size:
// bins of 1 % relative width from 0.01 µs to 1e8 µs (2,316 bins, 18 KiB). The median is
// the centre of the bin that holds the element of rank n/2 (the exact median's rank), so
// it is within 0.5 % of the exact one; values outside the range count in the end bins.
class MedianHistogram {
 public:
  void Add(double v);
  double Median() const;  // 0 when empty
  std::uint64_t count() const { return n_; }

 private:
  static constexpr double kLo = 1e-2, kRatio = 1.01;
  static constexpr int kBins = 2316;  // ceil(log(1e10) / log(1.01)) + 1
  std::array<std::uint64_t, kBins> bins_{};
  std::uint64_t n_ = 0;
};

// Per-sensor error figures accumulated frame by frame.
struct SensorStats {
  double mean_m = 0, max_m = 0, mean_deg = 0, max_deg = 0;  // means are sums until Finish()
  int n_pos = 0, n_rot = 0;
  int downweighted = 0;
};

// Running statistics of a run: what summary.json and the console summary report.
class TrackingStats {
 public:
  void Reset(std::size_t num_sensors);
  // One frame: its result and per sensor its errors (-1 where none) and down-weighting.
  void Add(const FrameResult& f, std::span<const double> position_error_m, std::span<const double> orientation_error_rad,
           std::span<const std::uint8_t> downweighted);
  void Finish();  // turns the sums into means

  std::size_t frames = 0;
  int failed = 0, poor = 0, reinitialised = 0, underdetermined = 0, budget_missed = 0, capped = 0;
  int iterations_max = 0;
  double iterations_sum = 0.0, solve_us_sum = 0.0;
  double position_error_sum_m = 0.0;  // over every position sample of every sensor
  std::size_t position_samples = 0;
  MedianHistogram solve_us;
  std::vector<SensorStats> sensors;
};

// What Finish() returns: the run without its frames.
struct TrackingSummary {
  std::string solver;
  TrackingStats stats;
  std::vector<std::string> warnings;
  int doubts = 0;
  double compute_s = 0.0;  // wall time of the steps
  bool interrupted = false;  // stopped before the trial's end (a signal): the frames are those tracked
};

// One frame for the tracker: one sample per model sensor (PrepareMeasurements's columns).
struct TrackerFrame {
  double time_s = 0.0;
  std::span<const Sample> samples;
  bool gap_filled = false;
};

class Tracker {
 public:
  // Allocates everything Step() needs. `model` must outlive the tracker. Checks of the
  // whole trial (units, up axis, observability: Track()) are the caller's; their
  // warnings join the summary through Warn(). Throws InputError for invalid options.
  void Initialize(const Model& model, const TrackingOptions& options);
  void Warn(std::string warning, bool doubt);

  // The first frame is assembled from the sensors (allocates once); later frames are
  // warm-started and allocate nothing, except when re-initialised or when a new pattern
  // of present sensors needs an observability check (both rare). Times must increase.
  const FrameResult& Step(const TrackerFrame& frame);

  // The latest frame's posture, segment poses and per-sensor errors (valid until the next Step).
  const State& state() const { return state_; }
  const std::vector<Pose>& X_world_segment() const { return X_; }
  std::span<const double> position_error_m() const { return pos_err_; }
  std::span<const double> orientation_error_rad() const { return rot_err_; }
  std::span<const std::uint8_t> downweighted() const { return down_; }
  const Model& model() const { return *model_; }
  std::size_t frames() const { return stats_.frames; }

  // The closing warnings (failed frames, solve quality, under-determined frames) and the
  // statistics. The tracker can be initialised again afterwards.
  TrackingSummary Finish();

 private:
  bool Underdetermined(double t, std::span<const Sample> samples);

  const Model* model_ = nullptr;
  TrackingOptions options_;
  std::unique_ptr<FrameSolver> solver_;
  std::vector<Sample> samples_, held_;
  std::vector<Pose> X_, X_candidate_;
  std::unique_ptr<KinematicsData> kd_;
  State state_, previous_, candidate_;
  double previous_time_s_ = 0.0, compute_s_ = 0.0;
  FrameResult frame_;
  std::vector<double> pos_err_, rot_err_;
  std::vector<std::uint8_t> down_;
  // Observability of a pattern of present sensors and active locks, by pattern.
  std::map<std::vector<bool>, bool> observable_cache_;
  std::vector<bool> key_;
  TrackingStats stats_;
  std::vector<std::string> warnings_;
  int doubts_ = 0;
};

// The checks of a trial before it is tracked (its model columns, PrepareMeasurements):
// units (throws), up axis (a warning that doubts the result), observability with every
// sensor the data provide (throws unless options.allow_underdetermined; then a warning).
void CheckTrackable(const Model& model, const Measurements& model_data, const TrackingOptions& options, Tracker& tracker);

// The statistics of a finished result (for results made elsewhere: OpenSim's IK tool).
TrackingStats StatsOf(const TrackingResult& result);

}  // namespace kinefit
