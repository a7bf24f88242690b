// TRC marker files (Motion Analysis / OpenSim):
//
//   PathFileType  4  (X/Y/Z)  walk.trc
//   DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  OrigDataStartFrame  OrigNumFrames
//   100       100         2          2           mm     100           1                   2
//   Frame#  Time  RASI           LASI
//                 X1  Y1  Z1     X2  Y2  Z2
//   1       0.00  1.0 2.0 3.0    4.0 5.0 6.0
//
// Coordinates are converted to metres on reading and from metres on writing; a missing
// marker (empty cells, any spelling of NaN, or cells missing at the end of a row) is NaN
// in all three coordinates.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace kinefit::io {

struct MarkerTable {
  double data_rate_hz = 0, camera_rate_hz = 0, orig_data_rate_hz = 0;
  std::string units;  // as in the file ("mm", "cm" or "m"); xyz_m is in metres regardless
  std::vector<std::string> marker_names;
  std::vector<int> frame_numbers;
  std::vector<double> time_s;
  Eigen::MatrixXd xyz_m;  // frames × 3·markers (x0 y0 z0 x1 ...), metres; NaN where missing
  std::vector<std::string> warnings;

  int MarkerIndex(std::string_view name) const;  // -1 if absent
  int num_frames() const { return static_cast<int>(time_s.size()); }
  int num_markers() const { return static_cast<int>(marker_names.size()); }
};

// Reads a TRC file. Throws InputError("FILE:LINE: ...") on bad input.
MarkerTable ReadTrc(const std::filesystem::path& path);
// Same, from text already in memory (also the fuzzing entry point).
MarkerTable ParseTrc(std::string_view text, const std::string& name_for_errors);

// Writes atomically, coordinates in `units` ("mm", "cm" or "m"); missing markers are
// written as empty cells. Throws InputError on an inconsistent table.
void WriteTrc(const std::filesystem::path& path, const MarkerTable& table, std::string_view units = "mm");
// The text WriteTrc writes; `file_name` goes into the PathFileType line.
std::string FormatTrc(const MarkerTable& table, std::string_view units = "mm",
                      std::string_view file_name = "kinefit.trc");

// Metres per unit for "mm", "cm", "m" (case-insensitive; also "millimeters" etc.), or 0
// when the unit is unknown.
double MetresPerUnit(std::string_view units);

}  // namespace kinefit::io
