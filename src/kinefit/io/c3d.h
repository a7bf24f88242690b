// C3D motion-capture files (c3d.org): reader for every encoding (Intel, DEC, MIPS ×
// int16, float) and a writer (Intel, float).
//
// Layout in brief: 512-byte blocks. Block 1 is the header (counts, scale, rate, data
// start, up to 18 events); the parameter section (block given by header byte 1) is a
// chain of groups and parameters; the data section holds, frame after frame, the 3-D
// points (x, y, z and a residual/camera word each) followed by that frame's analog
// samples. Every number in the file uses the processor encoding named by the 4th byte of
// the parameter section.
//
// The reader trusts nothing it has not checked against the file size: counts in the
// header and parameters are cross-checked, disagreements follow what the data hold and
// are reported in `warnings`, and malformed input throws
// InputError("FILE: byte OFFSET: ... expected ..., got ...").
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace kinefit::io {

// One parameter of the parameter section, decoded.
struct C3dParameter {
  std::string group, name, description;
  int type = 0;           // -1 char, 1 byte (signed), 2 int16, 4 float
  std::vector<int> dims;  // as in the file; empty for a scalar
  bool locked = false;    // negative name length in the file
  // Char arrays: one string per column of the first dimension (dims[0] characters each,
  // count = product of the other dims), trimmed of spaces and NULs.
  std::vector<std::string> strings;
  // Numeric types: all values in file order (first dimension varies fastest).
  std::vector<double> numbers;
};

struct C3dEvent {
  std::string context;  // EVENT:CONTEXTS ("Left", "Right", ...); empty for header events
  std::string label;    // EVENT:LABELS ("Foot Strike") or the header's 4-character label
  double time_s = 0;    // from the start of the recording (EVENT:TIMES minutes·60 + seconds)
};

struct C3dFile {
  enum class Processor { kIntel, kDec, kMips };
  Processor processor = Processor::kIntel;
  bool float_data = true;     // point/analog samples stored as floats (POINT:SCALE < 0)
  double point_scale = -1.0;  // as in the file; |scale| converts int16 samples and residuals
  double point_rate_hz = 0;
  int first_frame = 1;            // number of the first frame (1-based, as in the file)
  int max_interpolation_gap = 0;  // header word 6
  std::vector<std::string> point_labels, point_descriptions;
  std::string point_units;  // POINT:UNITS as in the file ("mm")
  // frames × 3·points (x0 y0 z0 x1 ...), metres, converted from POINT:UNITS; NaN where
  // the point is invalid (negative residual word).
  Eigen::MatrixXd points_m;
  // frames × points, in POINT:UNITS as stored (residual byte × |scale|); -1 where invalid.
  Eigen::MatrixXd residuals;
  // frames × points: the camera bits of the residual word (bit i = camera i+1 saw the
  // point); 0 where invalid.
  Eigen::MatrixXi camera_masks;

  double analog_rate_hz = 0;
  int analog_samples_per_frame = 0;  // analog samples per channel per point frame
  std::vector<std::string> analog_labels, analog_descriptions, analog_units;
  // analog samples × channels, scaled: (raw - offset) * scale * gen_scale.
  Eigen::MatrixXd analog;

  std::vector<C3dEvent> events;  // EVENT group, then header events not already there; by time
  std::vector<C3dParameter> parameters;
  std::vector<std::string> warnings;

  // Case-insensitive lookup ("POINT", "LABELS"); nullptr if absent.
  const C3dParameter* Find(std::string_view group, std::string_view name) const;
  int num_frames() const { return static_cast<int>(points_m.rows()); }
  int num_points() const { return static_cast<int>(point_labels.size()); }
  int PointIndex(std::string_view label) const;   // -1 if absent
  int AnalogIndex(std::string_view label) const;  // -1 if absent
};

// The whole file in memory (at most 2 GiB); io/c3d_reader.h reads its frames in blocks.
C3dFile ReadC3d(const std::filesystem::path& path);
// What Mokka's and ezc3d's summaries show (`kinefit c3d info`): encoding, counts, rates,
// units, first frame, manufacturer, force plates, events, then every group's parameters
// (arrays shortened to their first values), and the reader's warnings.
std::string DescribeC3d(const C3dFile& file);
// Parses the bytes of a C3D file; `name_for_errors` names it in messages (fuzzing entry).
C3dFile ParseC3d(std::string_view bytes, const std::string& name_for_errors);

// Writes an Intel float C3D: points in mm with residuals and camera masks (residuals are
// stored as bytes of |point_scale|, so they round-trip to within |point_scale|/2),
// POINT labels/descriptions (LABELS2... beyond 255), rate, analog channels (as floats,
// scale 1, offset 0) and events (EVENT group). Every parameter of a group other than
// POINT, ANALOG, TRIAL, EVENT(S) and MANUFACTURER (FORCE_PLATFORM, SUBJECTS, ...) is
// copied, plate CORNERS/ORIGIN converted to mm with the points. Atomic.
// Throws InputError when the file's fields are inconsistent.
void WriteC3d(const std::filesystem::path& path, const C3dFile& file);
std::string FormatC3d(const C3dFile& file);  // the bytes WriteC3d writes

}  // namespace kinefit::io
