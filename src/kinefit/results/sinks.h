// The per-frame output files written as the frames come (docs/formats.md): the rows of
// joint_angles.mot/.csv, segment_poses.csv, sensor_errors.csv and frames.csv go out a
// buffer at a time, so a run's memory does not grow with its length. Each file is written
// under a temporary name in its directory and renamed into place by Finish(); inside an
// output set's staging directory (common/output_set.h) the set's commit is the atomic
// step that publishes them.
#pragma once

#include <csignal>
#include <cstdio>
#include <optional>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "kinefit/ik/tracker.h"
#include "kinefit/results/outputs.h"

namespace kinefit {

class FrameBlocks;
struct ScannedTrial;

class TrackingSink {
 public:
  // Opens the files in `dir`; throws ResourceError when it cannot, InputError for names
  // the files cannot hold (CheckOutputNames, .mot header lines).
  TrackingSink(const std::filesystem::path& dir, const Model& model, const RunInfo& info);
  // Without Finish(): removes the partial files (an interrupted or failed run).
  ~TrackingSink();
  TrackingSink(const TrackingSink&) = delete;
  TrackingSink& operator=(const TrackingSink&) = delete;

  // One frame: the tracker's result, posture, segment poses and per-sensor errors (-1
  // where none). Throws rather than write a non-finite number, apart from the rows of NaN
  // of flagged frames under FillPolicy::kNaN (RunInfo::fill).
  void Add(const FrameResult& frame, const State& state, const std::vector<Pose>& X_world_segment,
           std::span<const double> position_error_m, std::span<const double> orientation_error_rad);
  // The latest frame's joint-angle row (degrees, metres; the .mot's columns).
  const Eigen::VectorXd& angle_row() const { return row_; }
  std::size_t frames() const { return frames_; }

  // Writes the .mot's header before its rows and summary.json (of `summary` and `info`:
  // the constructor's with the run's duration and rate), and moves every file to its
  // name. Returns their paths (the order of WriteTrackingOutputs).
  std::vector<std::filesystem::path> Finish(const TrackingSummary& summary, const RunInfo& info, const AngleErrors* truth);

 private:
  struct File;
  std::filesystem::path dir_;
  const Model& model_;
  AngleColumns columns_;
  FillPolicy fill_;
  io::NumericTable mot_;  // the .mot's name, header and labels (no rows)
  std::vector<std::unique_ptr<File>> files_;  // mot body, angles csv, poses, errors, frames
  Eigen::VectorXd row_;
  std::size_t frames_ = 0;
  double previous_t_ = 0.0;
  bool finished_ = false;
};

// Progress of a long run: `report(frames done, frames in all)` every `every_frames` frames
// of the loop (0: never). Calling it allocates nothing; what it prints is the caller's.
struct TrackingProgress {
  std::size_t every_frames = 0;
  std::function<void(std::size_t done, std::size_t total)> report;
};

// A run tracked straight into the sink's files.
struct StreamedRun {
  TrackingSummary summary;
  RunInfo info;                      // with the tracked frames' duration and rate
  std::optional<AngleErrors> truth;  // against the reference, when given
};

// Tracks `data` (the trial as read) frame by frame into the output files in `dir`: the
// checks and preparation of Track(), then one Tracker step and one sink row per frame,
// so nothing per frame is kept. When `*stop` becomes true (a signal) the run stops after
// the frame being solved and writes what it has as a complete result flagged as
// interrupted (summary.interrupted, a warning, summary.json "interrupted": true).
// `progress`, when given, hears of the frames as they are done.
StreamedRun TrackToFiles(const std::filesystem::path& dir, const Model& model, const Measurements& data,
                         const TrackingOptions& options, const RunInfo& info, const io::NumericTable* reference,
                         const volatile std::sig_atomic_t* stop = nullptr, const TrackingProgress* progress = nullptr);

// The same from a trial read in blocks (motion/measurement_blocks.h) after ScanTrial
// (ik/trial_stream.h) went over them: byte for byte the outputs of the above on the whole
// trial, in memory that does not grow with the trial.
StreamedRun TrackToFiles(const std::filesystem::path& dir, const Model& model, FrameBlocks& blocks,
                         const ScannedTrial& trial, const TrackingOptions& options, const RunInfo& info,
                         const io::NumericTable* reference, const volatile std::sig_atomic_t* stop = nullptr,
                         const TrackingProgress* progress = nullptr);

}  // namespace kinefit
