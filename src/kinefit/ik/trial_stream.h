// A trial tracked from blocks of frames (motion/measurement_blocks.h) in memory that does
// not grow with its length (docs/scale.md, "Streaming"): the model columns and gap filling
// of PrepareMeasurements with a bounded look-ahead, and the whole-trial checks of
// CheckTrackable from passes over the blocks before the tracking pass.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "kinefit/ik/tracker.h"
#include "kinefit/motion/measurement_blocks.h"

namespace kinefit {

// `data` in the model's sensor columns (MapSensors); throws InputError naming a data
// sensor the model lacks (PrepareMeasurements's message).
Measurements MapToModel(const Model& model, const Measurements& data);

// "sensor S has no data" (PrepareMeasurements's warning).
std::string NoDataWarning(const std::string& sensor);

// Linear between two samples (positions) and slerp (orientations), the lower quality.
Sample InterpolateSamples(const Sample& a, const Sample& b, double t);

// Gap filling (TrackingOptions::max_gap_fill_s) a frame at a time: a gap bounded by valid
// samples no more than max_gap_s apart is interpolated, as over the whole trial, holding
// only the frames of the last max_gap_s (its look-ahead). max_gap_s = 0: no filling.
class GapFiller {
 public:
  void Reset(std::size_t num_sensors, double max_gap_s, double quality);
  void Push(double time_s, std::span<const Sample> samples);  // times increase
  void Close();  // no more frames: the rest can go
  // The oldest frame not yet taken, once its gaps are decided; false when none is.
  // `samples` is resized to the sensors (allocates only the first time).
  bool Pop(double& time_s, std::vector<Sample>& samples, bool& filled);

 private:
  const Sample& At(std::uint64_t frame, std::size_t s) const;
  std::size_t ns_ = 0;
  double max_gap_s_ = 0.0, quality_ = 1.0;
  bool closed_ = false;
  // The frames [first_, first_ + count_) in a ring of `capacity_` slots.
  std::vector<double> time_;
  std::vector<Sample> ring_;
  std::size_t capacity_ = 0, head_ = 0, count_ = 0;
  std::uint64_t first_ = 0;
  // Per sensor: its last valid sample taken, and the gap's end found by a search ahead.
  std::vector<Sample> previous_;
  std::vector<double> previous_t_;
  std::vector<std::uint8_t> has_previous_;
  std::vector<std::uint64_t> end_, searched_to_;
};

// The frames of `blocks` as the tracker takes them: model columns, gap-filled.
class PreparedFrames {
 public:
  // Rewinds `blocks` (which must outlive this).
  PreparedFrames(const Model& model, FrameBlocks& blocks, const TrackingOptions& options);
  // The next frame (its samples valid until the next call); false at the end.
  bool Next(TrackerFrame& frame);
  const Measurements& columns() const { return mapped_; }  // the model columns' names and kinds

 private:
  const Model& model_;
  FrameBlocks& blocks_;
  Measurements raw_, mapped_;
  std::size_t next_ = 0;
  GapFiller filler_;
  bool fill_ = false;  // without gap filling the frames go out of the block as they are
  std::vector<Sample> out_;
  bool closed_ = false;
};

// What the checks of the whole trial need, from two passes over its frames.
struct ScannedTrial {
  std::size_t frames = 0;
  double first_time_s = 0.0, last_time_s = 0.0;
  std::vector<bool> ever;  // per model sensor: valid in some frame
  Measurements checked;    // the frames CheckUnits and CheckUpAxis look at (CheckedFrameStride)
  std::vector<std::string> warnings;  // PrepareMeasurements's (sensors without data)
};
// Validates `options`, then reads `blocks` twice. Throws InputError as PrepareMeasurements does.
ScannedTrial ScanTrial(const Model& model, FrameBlocks& blocks, const TrackingOptions& options);

// CheckTrackable (tracker.h) from a scan: the same checks on the same frames.
void CheckTrackable(const Model& model, const ScannedTrial& trial, const TrackingOptions& options, Tracker& tracker);

// The set-up every tracking loop starts with (Track(), TrackToFiles()): validates the
// options, initialises `tracker`, gives it the preparation's warnings and runs the checks
// of the whole trial. The first returns the trial's model columns (PrepareMeasurements)
// and which frames were gap-filled.
Measurements StartTracking(const Model& model, const Measurements& data, const TrackingOptions& options, Tracker& tracker,
                           std::vector<bool>& gap_filled);
void StartTracking(const Model& model, const ScannedTrial& trial, const TrackingOptions& options, Tracker& tracker);

}  // namespace kinefit
