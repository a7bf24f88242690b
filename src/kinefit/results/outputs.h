// What a tracking run writes (docs/formats.md): joint_angles.mot/.csv, segment_poses.csv,
// sensor_errors.csv, frames.csv, summary.json, and the console summary (thesis table 9-1).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "kinefit/ik/tracking.h"
#include "kinefit/kinematics/clinical_angles.h"
#include "kinefit/io/sto.h"

namespace kinefit {

// Joint-angle errors against a reference motion (truth.mot of virtual measurements, or a
// reference .mot with the same column labels), per coordinate label, degrees.
struct AngleErrors {
  std::vector<std::string> labels;  // "hip_flexion_r" ... (clinical), "<joint>_1" ... (Bryant)
  std::vector<double> max_deg, rms_deg;
};
// Compares at the result's frame times (the reference is interpolated linearly), in the
// convention of the reference's columns (ReferenceConvention). Columns of the reference
// that the model lacks are ignored; throws InputError when none match.
AngleErrors CompareAngles(const Model& model, const TrackingResult& result, const io::NumericTable& reference);
// The convention (clinical first) in which `reference` has a joint-angle column of the
// model, or none.
std::optional<AngleConvention> ReferenceConvention(const Model& model, const io::NumericTable& reference);

// The run's joint angles as joint_angles.mot holds them (degrees, metres), in the columns
// of `convention` (kinematics/clinical_angles.h: clinical for the built-in lower limb).
io::NumericTable AngleTable(const Model& model, const TrackingResult& result, AngleConvention convention);

struct RunInfo {
  std::string run_id;  // of the output set (common/output_set.h): in summary.json and the .mot header
  std::string model_name, data_path;
  double duration_s = 0.0;
  double rate_hz = 0.0;
  AngleConvention angles = AngleConvention::kClinical;  // of joint_angles.mot/.csv
  // Where the result came from: kinefit version, command line, options, input file
  // hashes (an object of strings and objects): summary.json's "provenance", and one
  // `kinefit_<key>=` line per entry in the .mot header.
  nlohmann::json provenance = nlohmann::json::object();
};

nlohmann::json SummaryJson(const Model& model, const TrackingResult& result, const RunInfo& info,
                           const AngleErrors* truth);

// Throws InputError, before any work, for a model whose names the outputs cannot hold:
// commas, quotes or control characters (CSV columns), whitespace in joint names (.mot labels).
void CheckOutputNames(const Model& model);

// Writes every output file into `dir` (each atomically) and returns their paths. Throws
// rather than write a non-finite number.
std::vector<std::filesystem::path> WriteTrackingOutputs(const std::filesystem::path& dir, const Model& model,
                                                        const TrackingResult& result, const RunInfo& info,
                                                        const AngleErrors* truth);

// Per-sensor mean/max errors and the run's figures, as a text table.
std::string FormatTrackingSummary(const Model& model, const TrackingResult& result, const RunInfo& info,
                                  const AngleErrors* truth);

}  // namespace kinefit
