// A trial's measurements a block of frames at a time (docs/scale.md, "Streaming"): what
// `kinefit ik` tracks from without holding the whole trial. The blocks are what
// LoadMeasurements (lab_files.h) would return, cut into consecutive pieces.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "kinefit/motion/measurements.h"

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
