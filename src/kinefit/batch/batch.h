// `kinefit batch`: calibrate every subject of a dataset and track each of its trials, in
// parallel threads, resumably, with a dataset summary (summary.csv) and page (index.html).
//
// OUT/<subject>/calibration/  subject.yaml, calibration.json (one output set)
// OUT/<subject>/<trial>/      what `kinefit ik` writes (one output set each)
// OUT/summary.csv, OUT/index.html
//
// Each set also holds batch.json: the hash of its inputs and options (file contents,
// option words, kinefit version) and the trial's summary row. A later run skips a set
// whose hash is unchanged. A trial that fails is reported in its row; the others go on.
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "kinefit/batch/dataset.h"
#include "kinefit/calibration/settings.h"
#include "kinefit/kinematics/clinical_angles.h"
#include "kinefit/results/tracking_setup.h"

namespace kinefit::batch {

// A subject's settings, parsed from its option words by the caller (the CLI's parsers).
struct TrialSettings : TrackingSettings {
  AngleConvention angles = AngleConvention::kClinical;
  double lowpass_hz = 0.0;            // > 0: zero-lag Butterworth on the markers first
  std::vector<double> time_range_s;   // {} or {t0, t1}
  bool no_report = false;
};
struct SubjectSettings {
  CalibrationSettings calibration;
  bool accept_problems = false;  // write and use a calibration that failed a check
  TrialSettings tracking;
};

struct Progress {
  int done = 0, total = 0;    // calibrations and trials
  double elapsed_s = 0.0, eta_s = 0.0;  // eta: from the mean time per finished task and the threads
  std::string last;           // "subject01/walk1: ok"
};

struct BatchOptions {
  std::filesystem::path out;
  int jobs = 0;                  // threads; 0: one per core
  nlohmann::json provenance;     // summary.json's provenance base (version, command line)
  std::function<void(const Progress&)> progress;  // called from the worker threads, one at a time
};

enum class TrialStatus { kOk, kFlagged, kFailed };  // flagged: tracked, with failed/poor frames or doubts
std::string_view ToString(TrialStatus s);

struct TrialRow {
  std::string subject, trial, data;
  TrialStatus status = TrialStatus::kFailed;
  bool resumed = false;               // finished by an earlier run with the same inputs and options
  int frames = 0, failed_frames = 0, poor_frames = 0, warnings = 0;
  double marker_rms_mm = 0.0;         // per-frame RMS of the marker errors, mean over frames
  std::string calibration;            // "LHip ok; LKnee hinge-like: axis used; ..."
  int calibration_problems = 0;
  double time_s = 0.0;                // wall time of this trial (read, track, write; its subject's calibration not included)
  std::string report;                 // relative to OUT; empty: none
  std::string message;                // why it failed, or the first warning
};

struct BatchResult {
  std::vector<TrialRow> rows;  // subject by subject, in dataset order
  int ok = 0, flagged = 0, failed = 0, resumed = 0;
  double wall_s = 0.0;
  unsigned threads = 0;
};

// `settings[k]` belongs to dataset.subjects[k]. Throws only for the output location
// (InputError, ResourceError); everything about one subject or trial goes into its rows.
BatchResult RunBatch(const Dataset& dataset, const std::vector<SubjectSettings>& settings, const BatchOptions& options);

// The files of the dataset's folder, from the rows.
std::string SummaryCsv(const BatchResult& result);
std::string IndexHtml(const Dataset& dataset, const BatchResult& result);

}  // namespace kinefit::batch
