#include "kinefit/batch/batch.h"

#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <optional>
#include <thread>

#include "kinefit/calibration/landmark_sensors.h"
#include "kinefit/common/error.h"
#include "kinefit/common/file_id.h"
#include "kinefit/common/files.h"
#include "kinefit/common/output_set.h"
#include "kinefit/common/text.h"
#include "kinefit/io/sto.h"
#include "kinefit/model/model_file.h"
#include "kinefit/model/model_spec.h"
#include "kinefit/motion/filter.h"
#include "kinefit/motion/lab_files.h"
#include "kinefit/opensim/osim_model.h"
#include "kinefit/report/report.h"
#include "kinefit/results/outputs.h"

namespace kinefit::batch {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

constexpr const char* kStateName = "batch.json";

double Seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

// A file's content hash, or the name itself for a built-in (no such file).
std::string InputHash(const std::string& path_or_builtin) {
  std::error_code ec;
  if (path_or_builtin.empty() || !fs::exists(path_or_builtin, ec)) return "builtin:" + path_or_builtin;
  std::string h = HashFile(path_or_builtin);
  if (fs::is_directory(path_or_builtin, ec) && fs::exists(fs::path(path_or_builtin) / "truth.mot", ec)) {
    h += "+" + HashFile(fs::path(path_or_builtin) / "truth.mot");  // the reference a synth folder carries
  }
  return h;
}

// The option words, and the content of every file they name (--weights FILE).
std::string OptionsText(const std::vector<std::string>& words) {
  std::string text = Join(words, " ");
  std::error_code ec;
  for (const std::string& w : words) {
    if (fs::is_regular_file(w, ec)) text += " " + HashFile(w);
  }
  return text;
}

std::string Key(const std::vector<std::string>& parts) {
  std::string all;
  for (const std::string& p : parts) all += p + '\x1f';
  return fmt::format("fnv1a64:{:016x}", Fnv1a64(all));
}

std::string CalibrationKey(const SubjectSource& s, const std::string& version) {
  std::vector<std::string> parts{"kinefit " + version, "calibrate", s.name, InputHash(s.model), InputHash(s.sensors), InputHash(s.map)};
  for (const std::string& e : s.calibration) parts.push_back(InputHash(e));
  parts.push_back(OptionsText(s.calibrate_options));
  return Key(parts);
}

std::string TrialKey(const std::string& calibration_key, const SubjectSource& s, const TrialSource& t, bool no_report) {
  return Key({calibration_key, "ik", t.name, InputHash(t.data), OptionsText(s.ik_options), no_report ? "no report" : "report"});
}

// A finished set's batch.json when its key is `key`.
std::optional<nlohmann::json> Finished(const fs::path& dir, const std::string& key) {
  std::error_code ec;
  if (!fs::exists(dir / kManifestName, ec) || !fs::exists(dir / kStateName, ec)) return std::nullopt;
  try {
    nlohmann::json j = nlohmann::json::parse(ReadFile(dir / kStateName));
    if (j.value("key", "") == key) return j;
  } catch (const std::exception&) {  // unreadable: do it again
  }
  return std::nullopt;
}

nlohmann::json RowJson(const TrialRow& r) {
  return {{"status", std::string(ToString(r.status))}, {"frames", r.frames}, {"failed_frames", r.failed_frames},
          {"poor_frames", r.poor_frames}, {"warnings", r.warnings}, {"marker_rms_mm", r.marker_rms_mm},
          {"time_s", r.time_s}, {"report", r.report}, {"message", r.message}};
}

void RowFromJson(const nlohmann::json& j, TrialRow* r) {
  const std::string status = j.value("status", "failed");
  r->status = status == "ok" ? TrialStatus::kOk : status == "flagged" ? TrialStatus::kFlagged : TrialStatus::kFailed;
  r->frames = j.value("frames", 0);
  r->failed_frames = j.value("failed_frames", 0);
  r->poor_frames = j.value("poor_frames", 0);
  r->warnings = j.value("warnings", 0);
  r->marker_rms_mm = j.value("marker_rms_mm", 0.0);
  r->time_s = j.value("time_s", 0.0);
  r->report = j.value("report", "");
  r->message = j.value("message", "");
}

// What every trial of a subject tracks with: the calibrated model, loaded once from its
// file (as `kinefit ik --model subject.yaml` would) and shared read-only by the threads.
struct SubjectRun {
  bool ok = false;
  std::string key, error, verdicts;
  int problems = 0;
  std::optional<Model> model;
};

std::string Verdicts(const CalibrationResult& r) {
  std::vector<std::string> v;
  for (const JointCalibration& j : r.joints) v.push_back(j.name + " " + std::string(ToString(j.verdict)));
  return Join(v, "; ");
}

// `kinefit calibrate` for one subject into OUT/<subject>/calibration/.
void Calibrate(const SubjectSource& s, const SubjectSettings& settings, const fs::path& dir, SubjectRun* run) {
  if (const auto done = Finished(dir, run->key); done && done->value("usable", false)) {
    run->verdicts = done->value("verdicts", "");
    run->problems = done->value("problems", 0);
  } else {
    OutputSet set(dir, "batch");
    std::vector<Measurements> raw;
    std::vector<std::string> names;
    for (const std::string& path : s.calibration) {
      raw.push_back(LoadMeasurements(path));
      names.push_back(LastName(path));
    }
    CalibrationInputs in = PrepareCalibrationInputs(opensim::LoadAnyModel(s.model, s.sensors), std::move(raw), s.map);
    const CalibrationOptions options = MakeCalibrationOptions(settings.calibration, names);
    CalibrationResult r = kinefit::Calibrate(in.generic, in.exercises, options);
    std::vector<std::string> landmark_sensors;
    for (const LandmarkCentre& l : options.landmark_centres) landmark_sensors.insert(landmark_sensors.end(), l.sensors.begin(), l.sensors.end());
    r.model = WithoutStaticOnlyLandmarks(r.model, in.exercises, landmark_sensors, nullptr);
    ModelSpec spec = ToSpec(r.model);
    spec.name = s.name;
    r.model = BuildModel(spec);
    run->verdicts = Verdicts(r);
    run->problems = static_cast<int>(r.problems.size());
    WriteCalibrationJson(set.staging() / "calibration.json", r);
    const bool usable = r.problems.empty() || settings.accept_problems;
    if (usable) {
      WriteFileAtomic(set.staging() / "subject.yaml",
                      ModelToYaml(r.model, "Subject model calibrated by `kinefit batch` from " + Join(names) + " (generic model " +
                                               r.generic_model_name + "; reference posture " + r.reference + ")."));
    }
    const nlohmann::json state = {{"key", run->key}, {"usable", usable}, {"verdicts", run->verdicts}, {"problems", run->problems}};
    WriteFileAtomic(set.staging() / kStateName, state.dump(2) + "\n");
    set.Commit();
    if (!usable) {
      run->error = fmt::format("calibration is not trustworthy ({} problem(s)): {}; see {} (or add --accept-problems to the "
                               "subject's calibrate options)", r.problems.size(), Join(r.problems, "; "), (dir / "calibration.json").string());
      return;
    }
  }
  run->model = opensim::LoadAnyModel((dir / "subject.yaml").string(), "");
  run->ok = true;
}

double MarkerRms_mm(const TrackingResult& r) {
  double sum = 0.0;
  int frames = 0;
  for (Eigen::Index f = 0; f < r.position_error_m.rows(); ++f) {
    double sq = 0.0;
    int n = 0;
    for (Eigen::Index s = 0; s < r.position_error_m.cols(); ++s) {
      const double e = r.position_error_m(f, s);
      if (e >= 0.0) sq += e * e, ++n;
    }
    if (n) sum += std::sqrt(sq / n), ++frames;
  }
  return frames ? 1e3 * sum / frames : 0.0;
}

// The reference motion a `kinefit synth` folder carries (truth.mot), as `kinefit ik` reads it.
std::optional<AngleErrors> CompareWithTruth(const Model& model, const TrackingResult& r, const std::string& data, fs::path* reference) {
  std::error_code ec;
  const fs::path truth = fs::path(data) / "truth.mot";
  if (!fs::is_directory(data, ec) || !fs::exists(truth, ec)) return std::nullopt;
  const io::NumericTable table = io::ReadSto(truth);
  if (!ReferenceConvention(model, table)) return std::nullopt;
  *reference = truth;
  return CompareAngles(model, r, table);
}

// `kinefit ik --model subject.yaml` for one trial into OUT/<subject>/<trial>/.
void Track(const SubjectSource& s, const SubjectRun& subject, const TrialSource& t, const TrialSettings& settings,
           const nlohmann::json& provenance, const fs::path& out, const std::string& key, TrialRow* row) {
  const fs::path dir = out / s.name / t.name;
  OutputSet set(dir, "batch");
  const fs::path& stage = set.staging();
  TrackingInputs in = PrepareTrackingInputs(*subject.model, LoadMeasurements(t.data), s.map, settings.locks);
  const Model& model = in.model;
  Measurements& data = in.data;
  CheckOutputNames(model);
  if (settings.time_range_s.size() == 2) data = CropToTimeRange(data, settings.time_range_s[0], settings.time_range_s[1]);
  if (settings.lowpass_hz > 0.0) LowpassMarkers(data, settings.lowpass_hz);
  const TrackingOptions o = MakeTrackingOptions(settings, model);
  const TrackingResult r = kinefit::Track(model, data, o);
  RunInfo info;
  info.run_id = set.run_id();
  info.model_name = model.name();
  info.data_path = t.data;
  info.duration_s = r.time_s.empty() ? 0.0 : r.time_s.back() - r.time_s.front();
  info.rate_hz = r.time_s.size() > 1 ? (r.time_s.size() - 1) / info.duration_s : 0.0;
  info.angles = settings.angles;
  info.provenance = provenance;
  info.provenance["model"] = model.name();
  info.provenance["inputs"] = {{t.data, InputHash(t.data)}, {"subject.yaml", HashFile(out / s.name / "calibration" / "subject.yaml")}};
  info.provenance["options"] = Join(s.ik_options, " ");
  fs::path reference;
  const std::optional<AngleErrors> truth = CompareWithTruth(model, r, t.data, &reference);
  WriteTrackingOutputs(stage, model, r, info, truth ? &*truth : nullptr);
  // as `kinefit run` does: the report shows the subject's calibration table
  WriteFileAtomic(stage / "calibration.json", ReadFile(out / s.name / "calibration" / "calibration.json"));
  if (in.sensors_from_map) WriteFileAtomic(stage / "model.yaml", "# kinefit run " + set.run_id() + "\n" + ModelToYaml(model, "the model kinefit batch used: sensors from map " + in.map_source));
  row->frames = static_cast<int>(r.frames.size());
  row->failed_frames = r.failed_frames;
  row->poor_frames = r.poor_frames;
  row->warnings = static_cast<int>(r.warnings.size());
  row->marker_rms_mm = MarkerRms_mm(r);
  row->status = r.failed_frames || r.poor_frames || r.doubts ? TrialStatus::kFlagged : TrialStatus::kOk;
  if (!r.warnings.empty()) row->message = r.warnings.front();
  if (!settings.no_report && r.frames.size() <= kMaxReportFrames) {
    ReportInput report;
    report.dir = stage;
    report.model = model;
    report.data = t.data;
    report.measurements = &data;
    report.reference = reference;
    WriteReport(report);
    row->report = (fs::path(s.name) / t.name / "report.html").string();
  }
  WriteFileAtomic(stage / kStateName, nlohmann::json{{"key", key}, {"row", RowJson(*row)}}.dump(2) + "\n");
  set.Commit();
}

// Runs task(0..n-1) on `threads` threads; each task catches its own errors.
void Parallel(std::size_t n, unsigned threads, const std::function<void(std::size_t)>& task) {
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t k; (k = next++) < n;) task(k);
  };
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < std::min<std::size_t>(threads, n); ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
}

// "InputError: ..." text of the exception in flight.
std::string CurrentError() {
  try {
    throw;
  } catch (const InputError& e) {
    return e.what();
  } catch (const ResourceError& e) {
    return std::string("out of resources: ") + e.what();
  } catch (const std::bad_alloc&) {
    return "out of memory";
  } catch (const std::exception& e) {
    return std::string("internal error: ") + e.what();
  }
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c == '\n' ? ' ' : c);
  return q + "\"";
}

std::string Html(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace

std::string_view ToString(TrialStatus s) {
  switch (s) {
    case TrialStatus::kOk: return "ok";
    case TrialStatus::kFlagged: return "flagged";
    case TrialStatus::kFailed: return "failed";
  }
  return "failed";
}

BatchResult RunBatch(const Dataset& dataset, const std::vector<SubjectSettings>& settings, const BatchOptions& options) {
  const Clock::time_point start = Clock::now();
  fs::create_directories(options.out);
  RequireWritableFile(options.out / "summary.csv");
  BatchResult result;
  result.threads = options.jobs > 0 ? static_cast<unsigned>(options.jobs) : std::max(1u, std::thread::hardware_concurrency());
  const std::string version = options.provenance.value("version", "");
  std::vector<SubjectRun> subjects(dataset.subjects.size());
  for (std::size_t k = 0; k < subjects.size(); ++k) subjects[k].key = CalibrationKey(dataset.subjects[k], version);
  struct TrialRef { std::size_t subject, trial; };
  std::vector<TrialRef> trials;
  for (std::size_t k = 0; k < dataset.subjects.size(); ++k) {
    for (std::size_t t = 0; t < dataset.subjects[k].trials.size(); ++t) trials.push_back({k, t});
  }
  std::mutex mutex;
  Progress progress;
  progress.total = static_cast<int>(subjects.size() + trials.size());
  auto report = [&](std::string last) {
    const std::lock_guard<std::mutex> lock(mutex);
    ++progress.done;
    progress.elapsed_s = Seconds(start);
    progress.eta_s = progress.elapsed_s / progress.done * (progress.total - progress.done);
    progress.last = std::move(last);
    if (options.progress) options.progress(progress);
  };
  Parallel(subjects.size(), result.threads, [&](std::size_t k) {
    const SubjectSource& s = dataset.subjects[k];
    try {
      Calibrate(s, settings[k], options.out / s.name / "calibration", &subjects[k]);
    } catch (...) {
      subjects[k].error = "calibration: " + CurrentError();
    }
    report(s.name + "/calibration: " + (subjects[k].ok ? "ok" : "failed"));
  });
  result.rows.resize(trials.size());
  Parallel(trials.size(), result.threads, [&](std::size_t k) {
    const SubjectSource& s = dataset.subjects[trials[k].subject];
    const TrialSource& t = s.trials[trials[k].trial];
    const SubjectRun& subject = subjects[trials[k].subject];
    TrialRow& row = result.rows[k];
    row.subject = s.name;
    row.trial = t.name;
    row.data = t.data;
    row.calibration = subject.verdicts;
    row.calibration_problems = subject.problems;
    const Clock::time_point t0 = Clock::now();
    if (!subject.ok) {
      row.message = subject.error;
    } else if (const std::string key = TrialKey(subject.key, s, t, settings[trials[k].subject].tracking.no_report); const auto done = Finished(options.out / s.name / t.name, key)) {
      RowFromJson(done->value("row", nlohmann::json::object()), &row);
      row.resumed = true;
    } else {
      try {
        TrialRow tracked = row;  // complete or not at all
        Track(s, subject, t, settings[trials[k].subject].tracking, options.provenance, options.out, key, &tracked);
        row = tracked;
      } catch (...) {
        row.status = TrialStatus::kFailed;
        row.message = CurrentError();
      }
      row.time_s = Seconds(t0);
    }
    report(s.name + "/" + t.name + ": " + std::string(ToString(row.status)));
  });
  for (const TrialRow& r : result.rows) {
    result.ok += r.status == TrialStatus::kOk;
    result.flagged += r.status == TrialStatus::kFlagged;
    result.failed += r.status == TrialStatus::kFailed;
    result.resumed += r.resumed;
  }
  WriteFileAtomic(options.out / "summary.csv", SummaryCsv(result));
  WriteFileAtomic(options.out / "index.html", IndexHtml(dataset, result));
  result.wall_s = Seconds(start);
  return result;
}

std::string SummaryCsv(const BatchResult& result) {
  std::string out =
      "subject,trial,status,resumed,frames,failed_frames,poor_frames,warnings,marker_rms_mm,calibration_problems,calibration,time_s,"
      "report,message,data\n";
  for (const TrialRow& r : result.rows) {
    out += fmt::format("{},{},{},{},{},{},{},{},{:.3f},{},{},{:.3f},{},{},{}\n", CsvField(r.subject), CsvField(r.trial),
                       ToString(r.status), r.resumed ? "yes" : "no", r.frames, r.failed_frames, r.poor_frames, r.warnings,
                       r.marker_rms_mm, r.calibration_problems, CsvField(r.calibration), r.time_s, CsvField(r.report),
                       CsvField(r.message), CsvField(r.data));
  }
  return out;
}

std::string IndexHtml(const Dataset& dataset, const BatchResult& result) {
  std::string out = fmt::format(
      "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>kinefit batch: {0}</title>\n"
      "<style>body{{font:14px system-ui,sans-serif;margin:2em}}table{{border-collapse:collapse}}td,th{{padding:.25em .6em;"
      "border-bottom:1px solid #ddd;text-align:left}}td.n{{text-align:right}}.failed{{color:#b00}}.flagged{{color:#a60}}</style>\n"
      "</head><body>\n<h1>kinefit batch</h1>\n<p>{0}: {1} trials, {2} ok, {3} flagged, {4} failed ({5} finished earlier). "
      "<a href=\"summary.csv\">summary.csv</a></p>\n<table>\n<tr><th>subject</th><th>trial</th><th>status</th><th>frames</th>"
      "<th>failed</th><th>poor</th><th>marker RMS, mm</th><th>calibration</th><th>time, s</th><th>message</th></tr>\n",
      Html(dataset.source.string()), result.rows.size(), result.ok, result.flagged, result.failed, result.resumed);
  for (const TrialRow& r : result.rows) {
    const std::string trial = r.report.empty() ? Html(r.trial) : fmt::format("<a href=\"{}\">{}</a>", Html(r.report), Html(r.trial));
    const std::string calibration = fmt::format("<a href=\"{}/calibration/calibration.json\">{}</a>", Html(r.subject),
                                                r.calibration_problems ? fmt::format("{} problem(s)", r.calibration_problems) : "ok");
    out += fmt::format("<tr class=\"{}\"><td>{}</td><td>{}</td><td>{}</td><td class=n>{}</td><td class=n>{}</td><td class=n>{}</td>"
                       "<td class=n>{:.1f}</td><td title=\"{}\">{}</td><td class=n>{:.2f}</td><td>{}</td></tr>\n",
                       ToString(r.status), Html(r.subject), trial, ToString(r.status), r.frames, r.failed_frames, r.poor_frames,
                       r.marker_rms_mm, Html(r.calibration), calibration, r.time_s, Html(r.message));
  }
  return out + "</table>\n</body></html>\n";
}

}  // namespace kinefit::batch
