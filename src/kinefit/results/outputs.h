// What a tracking run writes (docs/formats.md): joint_angles.mot/.csv, segment_poses.csv,
// sensor_errors.csv, frames.csv, summary.json, and the console summary (thesis table 9-1).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "kinefit/ik/tracker.h"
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
// The same frame by frame (a streamed run). `model` and `reference` must outlive it.
class AngleComparison {
 public:
  AngleComparison(const Model& model, const io::NumericTable& reference);
  void Add(double time_s, const State& state, const std::vector<Pose>& X_world_segment);
  AngleErrors Result() const;  // throws InputError when no column of the reference was compared

 private:
  struct Column {
    std::size_t k;  // in columns_
    int reference;  // column of the reference
    double max_deg = 0.0, sq = 0.0;
    int n = 0;
  };
  const Model& model_;
  const io::NumericTable& ref_;
  AngleColumns columns_;
  double scale_;
  Eigen::VectorXd row_;
  std::vector<Column> compared_;
  std::size_t i_ = 0;  // the reference row at or before the latest time
};
// The convention (clinical first) in which `reference` has a joint-angle column of the
// model, or none.
std::optional<AngleConvention> ReferenceConvention(const Model& model, const io::NumericTable& reference);

// The run's joint angles as joint_angles.mot holds them (degrees, metres), in the columns
// of `convention` (kinematics/clinical_angles.h: clinical for the built-in lower limb).
io::NumericTable AngleTable(const Model& model, const TrackingResult& result, AngleConvention convention);

// What joint_angles.mot/.csv and segment_poses.csv hold for a frame flagged `failed` or
// `underdetermined` in frames.csv (`filled` there): the tracker's posture (kHold: a failed
// frame keeps the last good posture, a segment without sensors is held by the prior), or
// NaN in every column but time (kNaN; the output set lets through only such rows, and only
// in those files: OutputSet::AllowNaNRows).
enum class FillPolicy { kHold, kNaN };
std::optional<FillPolicy> ParseFillPolicy(std::string_view name);  // "hold" | "nan"
// The files whose rows a FillPolicy::kNaN run may leave NaN.
inline constexpr const char* kNaNRowFiles[] = {"joint_angles.mot", "joint_angles.csv", "segment_poses.csv"};

struct RunInfo {
  std::string run_id;  // of the output set (common/output_set.h): in summary.json and the .mot header
  std::string model_name, data_path;
  double duration_s = 0.0;
  double rate_hz = 0.0;
  AngleConvention angles = AngleConvention::kClinical;  // of joint_angles.mot/.csv
  FillPolicy fill = FillPolicy::kHold;                   // of flagged frames' rows
  // Where the result came from: kinefit version, command line, options, input file
  // hashes (an object of strings and objects): summary.json's "provenance", one
  // `kinefit_<key>=` line per entry in the .mot header, and the first line of each CSV
  // (ProvenanceComment).
  nlohmann::json provenance = nlohmann::json::object();
  // Further top-level sections of summary.json (the OpenSim IK tool's "opensim").
  nlohmann::json sections = nlohmann::json::object();
};

// "# kinefit run <id>; provenance: {...}": one comment line (the JSON on one line) that
// begins each CSV output; our CSV readers skip lines starting with '#'.
std::string ProvenanceComment(const RunInfo& info);

// summary.json from the run's statistics (a streamed run) or from a whole result.
nlohmann::json SummaryJson(const Model& model, const TrackingSummary& summary, const RunInfo& info,
                           const AngleErrors* truth);
nlohmann::json SummaryJson(const Model& model, const TrackingResult& result, const RunInfo& info,
                           const AngleErrors* truth);
TrackingSummary SummaryOf(const TrackingResult& result);

// Writes summary.json; throws rather than write a non-finite number.
void WriteSummaryJson(const std::filesystem::path& path, const nlohmann::json& summary);

// Throws InputError, before any work, for a model whose names the outputs cannot hold:
// commas, quotes or control characters (CSV columns), whitespace in joint names (.mot labels).
void CheckOutputNames(const Model& model);

// Writes every output file into `dir` (each atomically) and returns their paths. Throws
// rather than write a non-finite number.
std::vector<std::filesystem::path> WriteTrackingOutputs(const std::filesystem::path& dir, const Model& model,
                                                        const TrackingResult& result, const RunInfo& info,
                                                        const AngleErrors* truth);

// Per-sensor mean/max errors and the run's figures, as a text table.
std::string FormatTrackingSummary(const Model& model, const TrackingSummary& summary, const RunInfo& info,
                                  const AngleErrors* truth);
std::string FormatTrackingSummary(const Model& model, const TrackingResult& result, const RunInfo& info,
                                  const AngleErrors* truth);

}  // namespace kinefit
