// The run report (docs/report.md): one self-contained HTML file, DIR/report.html, that
// shows a tracking run's summary, joint-angle curves against a reference, per-sensor
// errors, per-frame diagnostics, the calibration table (when DIR/calibration.json exists)
// and an animated 3D view of the model with its body and measured sensors.
//
// The page is a template built from report/web/ (uPlot, three.js) and embedded into the
// binary at build time; the data are computed here from the files a run wrote (results/
// outputs.h), the model and the measurements, and inlined as JSON. Opening the file needs
// no network and no node.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "kinefit/model/model.h"
#include "kinefit/motion/measurements.h"

namespace kinefit {

// The most frames a report draws: over an hour at 100 Hz (360 001 frames). Beyond
// ReportInput::max_motion_frames the 3D view's motion is decimated and the plots keep
// every frame, so the page grows by about 50 B per frame (docs/report.md, "Size and speed").
inline constexpr std::size_t kMaxReportFrames = 400'000;

struct ReportInput {
  std::filesystem::path dir;        // a tracking run's output directory (summary.json, ...)
  Model model;                      // the model the run tracked with (see ResolveReportModel)
  std::filesystem::path data;       // measurements; empty: summary.json's "data"
  // The measurements as the run saw them (sensor map applied), when the caller has them;
  // `data` is then only named in the report. Must outlive the call.
  const Measurements* measurements = nullptr;
  std::filesystem::path reference;  // reference .mot; empty: truth.mot beside the data, if any
  std::filesystem::path normal;     // normative band over the gait cycle (CSV, docs/report.md); empty: none
  std::filesystem::path out;        // empty: dir/report.html
  std::vector<double> time_range_s; // {T0, T1}: only the run's frames from T0 to T1 (s); empty: all
  // An existing report at `out` that shows something this one cannot (measured sensors
  // when the data file is gone, a reference, ...) is kept: WriteReport throws InputError.
  bool keep_better_report = false;
  // The most frames the 3D view's motion holds (12 min at 50 Hz, both ends); a longer
  // trial's motion is stored every ceil(frames / max)-th frame, its plots at every frame.
  // The measured markers are the costliest part of a frame (their noise does not compress).
  std::size_t max_motion_frames = 36'001;
};

struct ReportResult {
  std::filesystem::path path;
  std::size_t bytes = 0;
  std::vector<std::string> notes;  // what the report had to leave out, and why
};

// The model for `kinefit report DIR`: `model`/`sensors` as for `kinefit ik` when given;
// otherwise DIR/model.yaml, or the model.yaml beside the run's measurements (written by
// `kinefit synth`). Throws InputError saying what to pass when none is found.
Model ResolveReportModel(const std::filesystem::path& dir, const std::string& model, const std::string& sensors);

// The JSON the page renders (its layout: docs/report.md). Throws InputError when a
// required run file is missing or does not belong to `input.model`; optional parts
// (measurements, reference, calibration) that cannot be read become entries of "notes".
nlohmann::json BuildReportData(const ReportInput& input);

// `data` with every long numeric array replaced by {"$packed": [first, count, stride,
// exponent]} into one compressed stream, "$packed_stream" (docs/report.md); lossless.
nlohmann::json PackReportData(nlohmann::json data);

// The page: the embedded template with `data` packed and inlined.
std::string RenderReportHtml(const nlohmann::json& data);

// What a report's data show beyond the run's own files ("measured sensors", "a reference
// motion", "gait cycles", ...): a report that lost one of them is a poorer one.
std::vector<std::string> ReportParts(const nlohmann::json& data);

// BuildReportData + RenderReportHtml, written atomically.
ReportResult WriteReport(const ReportInput& input);

// The built template (report/web/), as embedded at build time.
std::string_view ReportTemplate();

}  // namespace kinefit
