// OpenSense orientation files: an OpenSim .sto whose cells are quaternions "w,x,y,z".
//
//   DataRate=100.000000
//   DataType=Quaternion
//   version=3
//   OpenSimVersion=4.1
//   endheader
//   time  pelvis_imu             femur_r_imu ...      <- tab-separated
//   0     0.51,0.45,-0.66,0.28   ...
//
// Quaternions are unit (w first) rotating the sensor frame into the world (lab) frame,
// as OpenSense defines them; the reader renormalises and rejects what cannot be one.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace kinefit::io {

struct OrientationTable {
  double rate_hz = 0;               // header DataRate (0 when absent)
  std::vector<std::string> labels;  // column labels without "time", e.g. "pelvis_imu"
  std::vector<double> time_s;       // one per frame, strictly increasing
  // frames × labels, row-major: q[frame * labels.size() + k]; unit norm.
  std::vector<Eigen::Quaterniond> q;
  std::vector<std::string> warnings;

  const Eigen::Quaterniond& at(std::size_t frame, std::size_t label) const { return q[frame * labels.size() + label]; }
  int Column(std::string_view label) const;  // -1 if absent
};

// Reads an OpenSense quaternion .sto. Throws InputError("FILE:LINE: ...") for bad cells
// (naming the column), NaN, zero-norm quaternions, wrong column counts, non-monotonic
// time, a missing 'endheader' or 'time' column. Quaternions are renormalised; a warning
// reports those whose norm was off by more than 1e-3.
OrientationTable ReadOpenSenseQuaternions(const std::filesystem::path& path);
OrientationTable ParseOpenSenseQuaternions(std::string_view text, const std::string& name_for_errors);

// Writes atomically in the layout above (DataType=Quaternion, version=3).
void WriteOpenSenseQuaternions(const std::filesystem::path& path, const OrientationTable& table);
std::string FormatOpenSenseQuaternions(const OrientationTable& table);

}  // namespace kinefit::io
