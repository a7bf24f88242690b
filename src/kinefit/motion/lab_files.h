// Measurements from lab files and back (docs/formats.md): the step between the plain
// values of kinefit::io (C3D, TRC, OpenSense quaternions; already in metres and
// seconds) and kinefit's Measurements. Every label becomes a sensor of its own, named
// by the label; a sensor map (sensor_map.h) then renames, selects and combines them.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "kinefit/io/c3d.h"
#include "kinefit/io/opensense.h"
#include "kinefit/io/trc.h"
#include "kinefit/motion/measurements.h"

namespace kinefit {

// TRC: every marker a position sensor; a missing marker (NaN) has quality 0. Throws
// InputError when the time column does not strictly increase (naming the frame).
Measurements MeasurementsFromMarkers(const io::MarkerTable& table);
// C3D points: every point a position sensor; an invalid point (negative residual word,
// NaN) has quality 0. Residuals are not turned into quality: they say how well the
// cameras agreed, not how well the marker follows the bone. Times are the recording's
// clock, (first_frame − 1 + i) / rate, so that they match the file's events.
Measurements MeasurementsFromC3d(const io::C3dFile& file);
// OpenSense quaternions: every IMU column an orientation sensor with
// R_world_sensor = R_world_file · R_file_sensor. OpenSense's own files hold the IMUs'
// world (z up, as kinefit's): identity suits them. OpenSense turns that world into
// OpenSim's y-up ground with its sensor_to_opensim_rotations (−π/2 about x); pass
// that rotation to get OpenSim's ground instead.
Measurements MeasurementsFromOrientations(const io::OrientationTable& table, const Mat3& R_world_file = Mat3::Identity());

enum class LabFormat { kKinefit, kC3d, kTrc, kOpenSense };
std::string_view ToString(LabFormat f);

struct LabData {
  LabFormat format = LabFormat::kKinefit;
  Measurements measurements;
  double rate_hz = 0.0;               // as the file declares it; 0 when it declares none
  std::vector<std::string> warnings;  // the reader's, each prefixed with the file name
};

// Reads any measurement file by its extension (case-insensitive): .c3d, .trc,
// .sto with DataType=Quaternion (OpenSense), kinefit's .tsv, or a directory written by
// `kinefit synth`. Throws InputError naming the file for anything else (joint-angle
// .mot/.sto files are references, not measurements).
LabData LoadLabData(const std::filesystem::path& path);
Measurements LoadMeasurements(const std::filesystem::path& path, std::vector<std::string>* warnings = nullptr);

// --- Back to lab files ---------------------------------------------------------------

// Frames 0, n, 2n, ... and the last one (as OpenSim's C3D-to-TRC test keeps it).
std::vector<std::size_t> EveryNthFrame(std::size_t num_frames, int n);
Measurements SelectFrames(const Measurements& m, const std::vector<std::size_t>& frames);

// The C3D's points as a TRC table: labels, frame numbers (first_frame + i), times as
// MeasurementsFromC3d, coordinates exactly as read.
io::MarkerTable MarkerTableFromC3d(const io::C3dFile& file);
io::MarkerTable SelectFrames(const io::MarkerTable& table, const std::vector<std::size_t>& frames);

// The position and combined sensors' positions (quality 0 → NaN). `rate_hz` goes into
// the header (0: from the mean time step). Throws InputError when there is none.
io::MarkerTable MarkerTableFromMeasurements(const Measurements& m, double rate_hz = 0.0);
// Likewise as C3D points (residual 0, valid; -1 where quality is 0). C3D stores a rate
// and a first frame, not times: throws InputError unless the frames are evenly spaced;
// a start time that is not a whole frame number is shifted to frame 1 (warned).
io::C3dFile C3dFromMeasurements(const Measurements& m, double rate_hz = 0.0,
                                std::vector<std::string>* warnings = nullptr);
// The orientation and combined sensors' orientations as OpenSense quaternions,
// R_file_sensor = R_file_world · R_world_sensor (a missing sample is written as its last
// valid value, or identity before the first: OpenSense files have no gaps; warned).
io::OrientationTable OrientationTableFromMeasurements(const Measurements& m, double rate_hz = 0.0,
                                                      const Mat3& R_file_world = Mat3::Identity(),
                                                      std::vector<std::string>* warnings = nullptr);

// `kinefit convert`: reads any file LoadLabData reads, optionally applies a sensor map
// and keeps every Nth frame, writes by the output's extension: .trc, .c3d, .tsv
// (kinefit measurements) or .sto (OpenSense quaternions). Without a map, C3D → TRC
// copies every point with its frame numbers. Throws InputError, before writing
// anything, for unsupported pairs and data the output cannot hold.
//
// From a C3D, `.sto` is its analog table and `.mot` its force plates' GRF (OpenSim
// external-loads columns), and `to = "opensim"` makes `out` a directory of OpenSim files
// named after the input, STEM.trc (markers), STEM_grf.mot + STEM_grf.xml (ExternalLoads),
// STEM_analog.sto and STEM_events.csv, each written when the C3D holds what it needs (at
// least one must). C3D → C3D without a map or --every keeps analogs, force-plate
// parameters and events.
struct ConvertOptions {
  std::string map;            // sensor map (built-in name or file); empty: labels as they are
  int every = 1;              // keep every Nth frame (and the last); >= 1
  std::string trc_units = "mm";  // units of a TRC output: mm, cm or m
  std::string to;             // "" (by the output's extension) or "opensim" (a directory)
  std::string grf_point = "origin";  // GRF point: "origin" (plate centre) or "cop"
  // ExternalLoads bodies: "PLATE=BODY" (1-based plate) overrides what the markers say
  // (io::FeetOnPlates: calcn_l / calcn_r, OpenSim's gait models' feet).
  std::vector<std::string> loads_bodies;
  std::vector<double> time_range_s;  // {T0, T1}: only those frames (markers and sensors; not analogs, GRF, --to opensim)
};
struct ConvertSummary {
  LabFormat from = LabFormat::kKinefit;
  std::string to;              // "trc", "c3d", "tsv", "sto", "mot", "opensim"
  std::size_t frames_in = 0, frames_out = 0, sensors_out = 0;
  std::vector<std::filesystem::path> written;  // the files written
  std::vector<std::string> warnings;
  std::vector<std::string> notes;  // what was decided (which foot on which plate)
};
ConvertSummary ConvertLabFile(const std::filesystem::path& in, const std::filesystem::path& out,
                              const ConvertOptions& options);

}  // namespace kinefit
