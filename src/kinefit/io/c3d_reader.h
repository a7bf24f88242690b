// A C3D file read a block of frames at a time (docs/scale.md, "Streaming"): the header
// and parameters are parsed as ReadC3d parses them, then the data section, fixed-size
// frames, is read with seek and read. Memory does not grow with the file and the
// whole-file input limit of ReadC3d does not apply. Points only: the analog samples of
// each frame are skipped.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include "kinefit/io/c3d.h"

namespace kinefit::io {

// Where the frames are and how their points are stored (found by the parameter parse).
struct C3dLayout {
  std::size_t data_begin = 0;   // byte of the first frame
  std::size_t frame_bytes = 0;  // points and analog samples of one frame
  std::size_t frames = 0;
  std::size_t points = 0;
  C3dFile::Processor processor = C3dFile::Processor::kIntel;
  bool float_data = true;
  double scale = -1.0;  // POINT:SCALE as followed
  double metres_per_unit = 1e-3;
};

class C3dReader {
 public:
  // Opens the file and reads all but its frames. Throws InputError as ReadC3d does,
  // ResourceError when the file cannot be opened.
  explicit C3dReader(const std::filesystem::path& path);
  ~C3dReader();
  C3dReader(const C3dReader&) = delete;
  C3dReader& operator=(const C3dReader&) = delete;

  // ReadC3d's file (labels, rate, first frame, events, parameters, warnings) without
  // frames: points_m, residuals, camera_masks and analog have no rows.
  const C3dFile& header() const { return header_; }
  std::size_t num_frames() const { return layout_.frames; }
  // Replaces `rows`'s points_m, residuals and camera_masks with the next frames, at most
  // `max_frames` (ReadC3d's rows). False when no frame is left. Throws InputError when the
  // file is shorter than when it was opened.
  bool Next(C3dFile& rows, std::size_t max_frames);
  void Rewind() { next_ = 0; }  // back to the first frame

 private:
  std::string file_;
  std::FILE* in_ = nullptr;
  C3dFile header_;
  C3dLayout layout_;
  std::size_t next_ = 0;
  std::string buffer_;
};

}  // namespace kinefit::io
