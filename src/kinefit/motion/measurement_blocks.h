// A trial's measurements a block of frames at a time (docs/scale.md, "Streaming"): what
// `kinefit ik` tracks from without holding the whole trial. The blocks are what
// LoadMeasurements (lab_files.h) would return, cut into consecutive pieces.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "kinefit/motion/measurements.h"
#include "kinefit/motion/sensor_map.h"

namespace kinefit {

class FrameBlocks {
 public:
  virtual ~FrameBlocks() = default;
  // The sensors of every block (names and kinds; no frames).
  virtual const Measurements& sensors() const = 0;
  // Replaces `block` with the next frames (same sensors every time); false at the end.
  // Throws InputError naming the file and the frame or line.
  virtual bool Next(Measurements& block) = 0;
  virtual void Rewind() = 0;  // back to the first frame
  // LoadMeasurements's warnings (file-prefixed); complete once Next() returned false.
  virtual std::vector<std::string> Warnings() const = 0;
};

// A TRC file (io/trc_reader.h), `frames_per_block` frames at a time. Throws InputError
// for a bad header; io::TrcNeedsWholeFile (from Next) when only ReadTrc can name its
// columns.
std::unique_ptr<FrameBlocks> OpenTrcBlocks(const std::filesystem::path& path, std::size_t frames_per_block = 4096);
// A C3D file (io/c3d_reader.h), `frames_per_block` frames at a time; the blocks carry
// the file's events. Throws InputError for bad parameters or an undefined frame rate.
std::unique_ptr<FrameBlocks> OpenC3dBlocks(const std::filesystem::path& path, std::size_t frames_per_block = 4096);
// OpenTrcBlocks or OpenC3dBlocks by the extension; nullptr for other formats.
std::unique_ptr<FrameBlocks> OpenLabFileBlocks(const std::filesystem::path& path, std::size_t frames_per_block = 4096);

// Whether ApplySensorMap (sensor_map.h) can map one block at a time as it maps the whole
// trial, and the model's sensors follow without the frames: the map has no cluster (a
// cluster's layout is a mean over the trial's frames), and `model` has sensors or the map
// gives every sensor's placement (else PlaceSensorsFromFrame picks a frame of the trial).
bool MapAppliesPerBlock(const SensorMap& map, const Model& model);
// `raw`'s blocks through `map` (its sensors and every block); MapAppliesPerBlock must hold.
std::unique_ptr<FrameBlocks> MapBlocks(std::unique_ptr<FrameBlocks> raw, SensorMap map);
// Only `raw`'s frames from t0_s to t1_s (CropToTimeRange, filter.h): every block is still
// read, for the warnings and errors of the whole file. Throws InputError as CropToTimeRange
// does (a start after the end at once, a range without frames at the end of the file).
std::unique_ptr<FrameBlocks> CropBlocks(std::unique_ptr<FrameBlocks> raw, double t0_s, double t1_s);

// DropImplausibleSamples (measurements.h) a block at a time: the same samples dropped,
// and the same warnings once every block went through.
class ImplausibleSamples {
 public:
  void Reset(std::size_t num_sensors);
  void Drop(Measurements& block);
  std::size_t total() const;
  std::vector<std::string> Warnings(const std::vector<std::string>& sensor_names) const;

 private:
  std::vector<std::size_t> dropped_;
  std::vector<double> first_t_;
};

}  // namespace kinefit
