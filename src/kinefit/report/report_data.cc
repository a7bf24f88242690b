// Assembles the report's JSON from the files of a tracking run (so `kinefit report DIR`
// and the report at the end of `kinefit ik` take the same path), the model and the
// measurements. The layout is documented in docs/report.md; report/web/src reads it.
#include "kinefit/report/report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <optional>
#include <tuple>

#include "kinefit/common/error.h"
#include "kinefit/common/file_id.h"
#include "kinefit/common/files.h"
#include "kinefit/common/text.h"
#include "kinefit/io/sto.h"
#include "kinefit/kinematics/clinical_angles.h"
#include "kinefit/kinematics/state.h"
#include "kinefit/math/so3.h"
#include "kinefit/math/units.h"
#include "kinefit/model/model_file.h"
#include "kinefit/motion/filter.h"
#include "kinefit/motion/gait_events.h"
#include "kinefit/motion/lab_files.h"
#include "kinefit/motion/measurements.h"
#include "kinefit/motion/sensor_map.h"

namespace kinefit {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Numbers are rounded to below what a reader can see: the model's geometry to 0.01 mm;
// per frame, positions to 0.1 mm, quaternions to 1e-4 (0.01°), angles to 0.01°, sensor
// errors to 0.1 mm / 0.01°, diagnostics to 0.01 mm / 0.01 µs. Every digit more costs about 3 bits per
// value and frame in the packed page (report_html.cc, docs/report.md "Size and speed").
double Round(double v, double per_unit) { return std::round(v * per_unit) / per_unit; }
constexpr double kMetre = 1e5, kTrack = 1e4, kQuat = 1e4, kAngle = 1e2, kMm = 1e2;

// A comma-separated file with a header line, as the run's writers produce it, read line by
// line into columns of numbers (a 1-hour run's files are hundreds of MB as text; as
// strings per cell they would take several times that).
struct Csv {
  std::string file;
  std::vector<std::string> header;
  std::vector<std::vector<double>> values;      // per column; NaN: empty or not a number
  std::vector<std::vector<std::string>> text;   // per column; filled only for a column with a cell that is not a number
  std::vector<int64_t> line_of_row;             // 1-based line numbers (comments and blank lines skipped)
  std::size_t rows() const { return line_of_row.size(); }
  int Column(std::string_view name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    return it == header.end() ? -1 : static_cast<int>(it - header.begin());
  }
  bool IsText(std::size_t col) const { return !text[col].empty(); }
  // The cell as a number; nullopt when empty (no sample) or not a number.
  std::optional<double> Number(std::size_t row, int col) const {
    if (col < 0 || static_cast<std::size_t>(col) >= values.size()) return std::nullopt;
    const double v = values[static_cast<std::size_t>(col)][row];
    return std::isfinite(v) ? std::optional<double>(v) : std::nullopt;
  }
};

Csv ReadCsv(const fs::path& path, std::string_view first_column = "time") {
  Csv csv;
  csv.file = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError::InFile(csv.file, "cannot be read (no such file, or no permission)");
  std::string line_text;
  int64_t line_no = 0;
  while (std::getline(in, line_text)) {
    ++line_no;
    std::string_view line = line_text;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (Trim(line).empty() || line.front() == '#') continue;
    if (csv.header.empty()) {
      for (auto c : SplitEach(line, ',')) csv.header.emplace_back(c);
      if (Trim(csv.header[0]) != first_column) break;
      csv.values.resize(csv.header.size());
      csv.text.resize(csv.header.size());
      continue;
    }
    std::size_t c = 0;
    for (auto cell : SplitEach(line, ',')) {
      if (c < csv.header.size()) {
        const std::string_view t = Trim(cell);
        const auto v = t.empty() ? std::nullopt : ParseDouble(t);
        if (!t.empty() && !v && !csv.IsText(c)) {  // a text column (termination): its cells kept as they are
          csv.text[c].reserve(csv.rows() + 1);
          for (double x : csv.values[c]) csv.text[c].push_back(std::isfinite(x) ? fmt::format("{}", x) : "");
        }
        csv.values[c].push_back(v && std::isfinite(*v) ? *v : NAN);
        if (csv.IsText(c)) csv.text[c].emplace_back(cell);
      }
      ++c;
    }
    if (c != csv.header.size()) {
      throw InputError::AtLine(csv.file, line_no, fmt::format("{} cells, the header has {}", c, csv.header.size()));
    }
    csv.line_of_row.push_back(line_no);
  }
  if (csv.header.empty() || Trim(csv.header[0]) != first_column) {
    throw InputError::InFile(csv.file, fmt::format("expected a header line starting with '{}'", first_column));
  }
  return csv;
}

// An empty array with room for n values (a long trial's series would otherwise take up
// to twice their size while they grow).
json ArrayFor(std::size_t n) {
  json a = json::array();
  a.get_ref<json::array_t&>().reserve(n);
  return a;
}

json NumberOrNull(std::optional<double> v, double per_unit) { return v ? json(Round(*v, per_unit)) : json(nullptr); }

json Vec3Json(const Vec3& v, double per_unit) {
  return json::array({Round(v.x(), per_unit), Round(v.y(), per_unit), Round(v.z(), per_unit)});
}

void AppendPoint(json& flat, const Vec3& v) {
  for (int k = 0; k < 3; ++k) flat.push_back(Round(v(k), kTrack));
}
void AppendQuat(json& flat, const Mat3& R) {
  const Quat q = QuatFromMatrix(R);
  for (double c : {q.w(), q.x(), q.y(), q.z()}) flat.push_back(Round(c, kQuat));
}
void AppendNulls(json& flat, int n) {
  for (int k = 0; k < n; ++k) flat.push_back(nullptr);
}

bool IsTranslation(const std::string& label) {
  return label.size() > 3 && (label.ends_with("_tx") || label.ends_with("_ty") || label.ends_with("_tz"));
}

std::string MismatchHint(const Model& model) {
  return fmt::format("is '{}' the model the run tracked with? Give --model and --sensors as for `kinefit ik`", model.name());
}

// The segment's simple shape, in its own frame: a line to each child joint; a leaf
// segment (the foot) points from its origin towards its farthest sensor, for its length.
json SegmentBones(const Model& model, int s) {
  const Segment& seg = model.segments()[static_cast<std::size_t>(s)];
  json bones = json::array();
  for (int j : seg.child_joints) {
    const Vec3 end = model.joints()[static_cast<std::size_t>(j)].X_parent_jointP.p;
    if (end.norm() > 1e-6) bones.push_back(json::array({0.0, 0.0, 0.0, Round(end.x(), kMetre), Round(end.y(), kMetre), Round(end.z(), kMetre)}));
  }
  if (seg.child_joints.empty() && seg.length_m > 0.0) {
    Vec3 dir = -Vec3::UnitZ();  // distal, by the model's convention (3-axis up the bone)
    double farthest = 0.0;
    for (int k : model.SensorsOn(s)) {
      const Vec3& p = model.sensors()[static_cast<std::size_t>(k)].X_segment_sensor.p;
      if (p.norm() > farthest) {
        farthest = p.norm();
        dir = p.normalized();
      }
    }
    const Vec3 end = seg.length_m * dir;
    bones.push_back(json::array({0.0, 0.0, 0.0, Round(end.x(), kMetre), Round(end.y(), kMetre), Round(end.z(), kMetre)}));
  }
  return bones;
}

json ModelJson(const Model& model) {
  json m;
  m["name"] = model.name();
  json segments = json::array();
  for (std::size_t s = 0; s < model.segments().size(); ++s) {
    const Segment& seg = model.segments()[s];
    segments.push_back({{"name", seg.name},
                        {"parent_joint", seg.parent_joint},
                        {"length_m", Round(seg.length_m, kMetre)},
                        {"bones", SegmentBones(model, static_cast<int>(s))}});
  }
  m["segments"] = segments;
  json joints = json::array();
  for (const Joint& j : model.joints()) {
    joints.push_back({{"name", j.name}, {"type", std::string(ToString(j.type))}, {"parent", j.parent}, {"child", j.child},
                      {"centre_on_parent_m", Vec3Json(j.X_parent_jointP.p, kMetre)},
                      {"centre_on_child_m", Vec3Json(j.X_child_jointC.p, kMetre)}});
  }
  m["joints"] = joints;
  json sensors = json::array();
  for (const Sensor& s : model.sensors()) {
    sensors.push_back({{"name", s.name},
                       {"kind", std::string(ToString(s.kind))},
                       {"segment", s.segment},
                       {"position", MeasuresPosition(s.kind)},
                       {"orientation", MeasuresOrientation(s.kind)},
                       {"position_on_segment_m", Vec3Json(s.X_segment_sensor.p, kMetre)}});
    if (MeasuresOrientation(s.kind)) {
      json q = json::array();
      AppendQuat(q, s.X_segment_sensor.R);
      sensors.back()["orientation_on_segment"] = std::move(q);
    }
  }
  m["sensors"] = sensors;
  return m;
}

// The frames a report shows: [first, first + count) of the run's `total`.
struct FrameWindow {
  std::size_t first = 0, count = 0, total = 0;
};

// The frames whose times are inside `range_s` ({T0, T1}; empty: all of them).
FrameWindow WindowOf(const std::vector<double>& time, const std::vector<double>& range_s, const std::string& file) {
  FrameWindow w{0, time.size(), time.size()};
  if (range_s.empty()) return w;
  if (range_s.size() != 2 || !(range_s[0] <= range_s[1])) {
    throw InputError("--time-range takes two times in seconds, start <= end, e.g. --time-range 0.4 1.6");
  }
  const auto lo = std::lower_bound(time.begin(), time.end(), range_s[0] - 1e-9);
  const auto hi = std::upper_bound(time.begin(), time.end(), range_s[1] + 1e-9);
  w.first = static_cast<std::size_t>(lo - time.begin());
  w.count = hi > lo ? static_cast<std::size_t>(hi - lo) : 0;
  if (w.count == 0) {
    throw InputError::InFile(file, fmt::format("has no frame in --time-range {} {} (the run spans {} to {} s)", range_s[0], range_s[1],
                                               time.empty() ? 0.0 : time.front(), time.empty() ? 0.0 : time.back()));
  }
  return w;
}

template <class Vector>
void KeepWindow(Vector& v, FrameWindow w) {
  v.erase(v.begin() + static_cast<std::ptrdiff_t>(w.first + w.count), v.end());
  v.erase(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(w.first));
}

// `csv` with only the window's rows; refused when it does not have the run's frames.
void KeepRows(Csv& csv, FrameWindow w) {
  if (csv.rows() != w.total) throw InputError::InFile(csv.file, fmt::format("has {} rows, segment_poses.csv {}", csv.rows(), w.total));
  for (auto& column : csv.values) KeepWindow(column, w);
  for (auto& column : csv.text) if (!column.empty()) KeepWindow(column, w);
  KeepWindow(csv.line_of_row, w);
}

// segment_poses.csv: per frame of the window the time and every segment's pose (the
// file's text is not kept: a 1-hour run's is hundreds of MB).
std::vector<std::vector<Pose>> ReadSegmentPoses(const fs::path& path, const Model& model, const std::vector<double>& range_s,
                                                std::vector<double>* time_out, FrameWindow* window) {
  Csv poses = ReadCsv(path);
  if (poses.rows() == 0) throw InputError::InFile(poses.file, "has no frames");
  *window = WindowOf(poses.values[0], range_s, poses.file);
  KeepRows(poses, *window);
  const std::size_t nf = poses.rows();
  if (nf > kMaxReportFrames) {
    throw InputError::InFile(poses.file, fmt::format("has {} frames; a report draws at most {} (over an hour at 100 Hz): "
                                                     "draw a part of it (--time-range), or track at a lower --rate",
                                                     nf, kMaxReportFrames));
  }
  const std::size_t nseg = model.segments().size();
  std::vector<double>& time = *time_out;
  time.assign(nf, 0.0);
  for (std::size_t f = 0; f < nf; ++f) {
    const auto t = poses.Number(f, 0);
    if (!t) throw InputError::AtLine(poses.file, poses.line_of_row[f], "missing or bad time");
    time[f] = *t;
  }
  std::vector<std::vector<Pose>> X(nf, std::vector<Pose>(nseg));
  for (std::size_t s = 0; s < nseg; ++s) {
    const std::string& name = model.segments()[s].name;
    const int c = poses.Column(name + "_x");
    if (c < 0 || static_cast<std::size_t>(c) + 6 >= poses.header.size() || poses.header[static_cast<std::size_t>(c) + 6] != name + "_qz") {
      throw InputError::InFile(poses.file, "has no pose columns for segment '" + name + "': " + MismatchHint(model));
    }
    std::optional<std::size_t> first_solved;
    for (std::size_t f = 0; f < nf; ++f) {
      double v[7];
      int given = 0;
      for (int k = 0; k < 7; ++k) {
        const auto x = poses.Number(f, c + k);
        v[k] = x.value_or(NAN);
        given += x.has_value();
      }
      if (given == 0) {  // a frame without a result (ik --fill nan): drawn at the nearest solved pose
        if (f > 0) X[f][s] = X[f - 1][s];
        continue;
      }
      if (given < 7) throw InputError::AtLine(poses.file, poses.line_of_row[f], "missing or bad pose value of '" + name + "'");
      X[f][s] = Pose{MatrixFromQuat(Quat(v[3], v[4], v[5], v[6])), Vec3(v[0], v[1], v[2])};
      if (!first_solved) first_solved = f;
    }
    for (std::size_t f = 0; first_solved && f < *first_solved; ++f) X[f][s] = X[*first_solved][s];
  }
  return X;
}

// The run's measurements as `kinefit ik` read them: the file (kinefit's own or a lab file)
// through the run's sensor map and cropped to its --time-range, as summary.json's
// provenance options record them; not low-pass filtered.
Measurements ReadRunMeasurements(const fs::path& path, const json& options) {
  Measurements m = LoadMeasurements(path);
  if (options.contains("map") && options["map"].is_string()) m = ApplySensorMap(LoadSensorMap(options["map"].get<std::string>()), m);
  if (options.contains("time_range_s") && options["time_range_s"].is_array() && options["time_range_s"].size() == 2) {
    m = CropToTimeRange(m, options["time_range_s"][0].get<double>(), options["time_range_s"][1].get<double>());
  }
  return m;
}

// How far the low-pass filter moved a marker in each frame (mm; null without both samples).
json LowpassShift(const Measurements& filtered, const Measurements& raw, int column, const std::vector<long>& filtered_frame,
                  const std::vector<long>& raw_frame) {
  const int raw_column = raw.FindSensor(filtered.sensor_names[static_cast<std::size_t>(column)]);
  json shift = ArrayFor(filtered_frame.size());
  for (std::size_t f = 0; f < filtered_frame.size(); ++f) {
    const Sample* a = filtered_frame[f] >= 0 ? &filtered.at(static_cast<std::size_t>(filtered_frame[f]), static_cast<std::size_t>(column)) : nullptr;
    const Sample* b = raw_column >= 0 && raw_frame[f] >= 0 ? &raw.at(static_cast<std::size_t>(raw_frame[f]), static_cast<std::size_t>(raw_column)) : nullptr;
    shift.push_back(a && b && a->valid() && b->valid() ? json(Round(1e3 * (a->p_world - b->p_world).norm(), 1e1)) : json(nullptr));
  }
  return shift;
}

// Where the run's measurements are: the caller's path, else summary.json's "data"
// (relative to the working directory of the run, or to DIR).
std::optional<fs::path> DataPath(const ReportInput& in, const json& summary) {
  fs::path p = in.data;
  if (p.empty() && summary.contains("data") && summary["data"].is_string()) p = summary["data"].get<std::string>();
  if (p.empty()) return std::nullopt;
  if (fs::exists(p)) return p;
  if (p.is_relative() && fs::exists(in.dir / p)) return in.dir / p;
  return p;  // reported missing by the reader
}

// Index of the data frame at time t (nearest within half a step), or -1.
long NearestFrame(const std::vector<double>& times, double t) {
  if (times.empty()) return -1;
  const auto it = std::lower_bound(times.begin(), times.end(), t);
  std::size_t best = it == times.end() ? times.size() - 1 : static_cast<std::size_t>(it - times.begin());
  if (best > 0 && std::abs(times[best - 1] - t) < std::abs(times[best] - t)) --best;
  const double step = times.size() > 1 ? (times.back() - times.front()) / static_cast<double>(times.size() - 1) : 1.0;
  return std::abs(times[best] - t) <= 0.5 * step + 1e-9 ? static_cast<long>(best) : -1;
}

// Linear interpolation of a reference column at t; nullopt outside its time span.
std::optional<double> Interpolate(const io::NumericTable& ref, int col, double t) {
  const auto& ts = ref.time_s;
  if (ts.empty() || t < ts.front() - 1e-9 || t > ts.back() + 1e-9) return std::nullopt;
  const auto it = std::upper_bound(ts.begin(), ts.end(), t);
  const std::size_t i = it == ts.begin() ? 0 : static_cast<std::size_t>(it - ts.begin()) - 1;
  const double v0 = ref.values(static_cast<Eigen::Index>(i), col);
  if (i + 1 >= ts.size() || t <= ts[i]) return v0;
  const double u = (t - ts[i]) / (ts[i + 1] - ts[i]);
  return (1.0 - u) * v0 + u * ref.values(static_cast<Eigen::Index>(i + 1), col);
}

// The reference's column for a label: the same name, else OpenSim's name for it (an
// OpenSim .mot has pelvis_list where kinefit's clinical columns say pelvis_obliquity).
int ReferenceColumn(const io::NumericTable& ref, const std::string& label) {
  static constexpr std::pair<std::string_view, std::string_view> kOpenSimNames[] = {{"pelvis_obliquity", "pelvis_list"}};
  if (const int c = ref.Column(label); c >= 0) return c;
  for (const auto& [ours, theirs] : kOpenSimNames) {
    if (label == ours) return ref.Column(std::string(theirs));
  }
  return -1;
}

// --- Gait cycles (docs/report.md) ------------------------------------------------------

constexpr int kCyclePoints = 101;  // 0, 1, ..., 100 % of the cycle

// `series` at t, linear between the frames (times strictly increasing); NaN outside.
double At(const std::vector<double>& time, const std::vector<double>& series, double t) {
  if (time.empty() || t < time.front() - 1e-9 || t > time.back() + 1e-9) return NAN;
  const auto it = std::upper_bound(time.begin(), time.end(), t);
  const std::size_t i = it == time.begin() ? 0 : static_cast<std::size_t>(it - time.begin()) - 1;
  if (i + 1 >= time.size()) return series[i];
  const double u = (t - time[i]) / (time[i + 1] - time[i]);
  return (1.0 - u) * series[i] + u * series[i + 1];
}

// A normative band (docs/report.md, "Normative band"): `percent,<quantity>_mean,
// <quantity>_sd,...` rows over the cycle, resampled to the report's 0..100 %.
json NormalJson(const fs::path& path, int points) {
  const Csv csv = ReadCsv(path, "percent");
  if (csv.rows() < 2) throw InputError::InFile(csv.file, "needs at least two rows (percent of the gait cycle, 0 to 100)");
  std::vector<double> pct;
  for (std::size_t r = 0; r < csv.rows(); ++r) {
    const auto p = csv.Number(r, 0);
    if (!p || *p < 0.0 || *p > 100.0 || (!pct.empty() && *p <= pct.back())) {
      throw InputError::AtLine(csv.file, csv.line_of_row[r], "expected a percent of the cycle in 0..100, increasing from row to row");
    }
    pct.push_back(*p);
  }
  json curves = json::object();
  for (std::size_t c = 1; c < csv.header.size(); ++c) {
    const std::string name(Trim(csv.header[c]));
    if (!name.ends_with("_mean")) continue;
    const std::string quantity = name.substr(0, name.size() - 5);
    const int sd_col = csv.Column(quantity + "_sd");
    if (sd_col < 0) throw InputError::InFile(csv.file, "has '" + name + "' but no '" + quantity + "_sd' column");
    std::vector<double> mean(csv.rows()), sd(csv.rows());
    for (std::size_t r = 0; r < csv.rows(); ++r) {
      const auto m = csv.Number(r, static_cast<int>(c)), d = csv.Number(r, sd_col);
      mean[r] = m ? *m : NAN;
      sd[r] = d ? *d : NAN;
    }
    json jm = json::array(), jd = json::array();
    for (int p = 0; p < points; ++p) {
      const double at = 100.0 * p / (points - 1), m = At(pct, mean, at), d = At(pct, sd, at);
      jm.push_back(std::isfinite(m) ? json(Round(m, kAngle)) : json(nullptr));
      jd.push_back(std::isfinite(d) ? json(Round(d, kAngle)) : json(nullptr));
    }
    curves[quantity] = {{"mean", std::move(jm)}, {"sd", std::move(jd)}};
  }
  if (curves.empty()) throw InputError::InFile(csv.file, "has no '<quantity>_mean' and '<quantity>_sd' columns (e.g. knee_angle_mean,knee_angle_sd)");
  return {{"path", path.string()}, {"curves", std::move(curves)}};
}

json MeanSd(const std::vector<double>& v, double per_unit) {
  double sum = 0.0, sum2 = 0.0;
  int n = 0;
  for (double x : v) {
    if (!std::isfinite(x)) continue;
    sum += x;
    ++n;
  }
  if (n == 0) return {{"mean", nullptr}, {"sd", nullptr}, {"n", 0}};
  const double mean = sum / n;
  for (double x : v) if (std::isfinite(x)) sum2 += (x - mean) * (x - mean);
  return {{"mean", Round(mean, per_unit)}, {"sd", n > 1 ? json(Round(std::sqrt(sum2 / (n - 1)), per_unit)) : json(nullptr)}, {"n", n}};
}

// Walking alternates: a detected stride of one foot holds exactly one strike of the other
// (periodic movements that are not gait, such as calibration exercises, fail this).
bool Alternates(const GaitCycle& c, const std::vector<TrialEvent>& events, GaitSide other) {
  const std::string context = other == GaitSide::kLeft ? "Left" : "Right";
  int n = 0;
  for (const TrialEvent& e : events) {
    n += e.context == context && e.label == "Foot Strike" && e.time_s > c.strike_s && e.time_s < c.next_strike_s;
  }
  return n == 1;
}

// Cycles per side from the recording's events, else detected from the tracked heels and
// toes; each angle curve time-normalised over every cycle (mean ± SD at 0..100 %), the
// foot-off split and the cycle table. Null when the trial holds no whole cycle.
// `unsupported[f]`: frame f failed or had a segment without sensors (frames.csv); its
// posture is held or extrapolated, not measured, so detection must not see it (a walk
// through a small volume would otherwise give cycles made of extrapolated feet).
json GaitJson(const Model& model, const std::vector<double>& time, const std::vector<std::vector<Pose>>& X, const std::vector<TrialEvent>& events,
              const std::vector<std::vector<double>>& angles, const std::vector<bool>& unsupported, json& notes) {
  const double t0 = time.front(), t1 = time.back();
  std::vector<GaitCycle> cycles[2];
  std::string source;
  GaitTracks tracks;
  std::string why;
  const bool have_tracks = GaitTracksFromModel(model, time, X, &tracks, &why);
  if (have_tracks) {
    const Vec3 none = Vec3::Constant(NAN);
    for (std::size_t f = 0; f < unsupported.size() && f < tracks.pelvis.size(); ++f) {
      if (!unsupported[f]) continue;
      tracks.pelvis[f] = none;
      for (int s = 0; s < 2; ++s) tracks.heel[s][f] = tracks.toe[s][f] = none;
    }
  }
  if (!events.empty()) {
    for (int s = 0; s < 2; ++s) cycles[s] = GaitCyclesFromEvents(events, static_cast<GaitSide>(s), t0, t1);
    if (!cycles[0].empty() || !cycles[1].empty()) source = "events";
    else notes.push_back("the recording's events give no whole gait cycle (foot strike to foot strike) within the tracked frames");
  }
  if (source.empty() && have_tracks) {
    const std::vector<TrialEvent> detected = DetectGaitEvents(tracks);
    std::vector<GaitCycle> found[2];
    for (int s = 0; s < 2; ++s) found[s] = GaitCyclesFromEvents(detected, static_cast<GaitSide>(s), t0, t1);
    // A cycle across unsupported frames has its middle events missing: not a cycle.
    std::vector<std::size_t> unsupported_before(time.size() + 1, 0);  // count in frames [0, f)
    for (std::size_t f = 0; f < time.size(); ++f) {
      unsupported_before[f + 1] = unsupported_before[f] + (f < unsupported.size() && unsupported[f]);
    }
    auto spans_unsupported = [&](const GaitCycle& c) {
      const auto first = std::lower_bound(time.begin(), time.end(), c.strike_s) - time.begin();
      const auto last = std::upper_bound(time.begin(), time.end(), c.next_strike_s) - time.begin();
      return unsupported_before[static_cast<std::size_t>(last)] > unsupported_before[static_cast<std::size_t>(first)];
    };
    for (int s = 0; s < 2; ++s) {
      for (const GaitCycle& c : found[s]) {
        if (std::isfinite(c.foot_off_s) && Alternates(c, detected, static_cast<GaitSide>(1 - s)) && !spans_unsupported(c)) {
          cycles[s].push_back(c);
        }
      }
    }
    if (!cycles[0].empty() || !cycles[1].empty()) source = "detected";
  }
  if (source.empty()) return nullptr;

  // Forward and up for step lengths: as the detection takes them.
  Vec3 forward = Vec3::Zero(), up = Vec3::Zero();
  if (have_tracks) {
    for (int s = 0; s < 2; ++s) {
      for (std::size_t f = 0; f < time.size(); ++f) {
        if (!tracks.pelvis[f].allFinite()) continue;  // an unsupported frame
        forward += tracks.toe[s][f] - tracks.heel[s][f];
        up += tracks.pelvis[f] - tracks.heel[s][f];
      }
    }
    up.normalize();
    forward -= forward.dot(up) * up;
    forward.normalize();
  }
  auto heel_at = [&](int s, double t) {
    const long f = NearestFrame(time, t);
    return tracks.heel[s][static_cast<std::size_t>(std::max(0L, f))];
  };

  json sides = json::array();
  std::vector<double> all_strides;
  for (int s = 0; s < 2; ++s) {
    json side = {{"side", std::string(ToString(static_cast<GaitSide>(s)))}};
    json table = json::array();
    std::vector<double> strides, stances, steps, offs;
    for (const GaitCycle& c : cycles[s]) {
      const double stance = std::isfinite(c.foot_off_s) ? 100.0 * (c.foot_off_s - c.strike_s) / c.stride_s() : NAN;
      // Step length: how far this heel lands in front of the other one.
      const double step = have_tracks ? (heel_at(s, c.strike_s) - heel_at(1 - s, c.strike_s)).dot(forward) : NAN;
      table.push_back({{"start_s", Round(c.strike_s, 1e4)},
                       {"foot_off_s", std::isfinite(c.foot_off_s) ? json(Round(c.foot_off_s, 1e4)) : json(nullptr)},
                       {"end_s", Round(c.next_strike_s, 1e4)},
                       {"stride_s", Round(c.stride_s(), 1e4)},
                       {"stance_pct", std::isfinite(stance) ? json(Round(stance, 100)) : json(nullptr)},
                       {"step_length_m", std::isfinite(step) ? json(Round(step, kMetre)) : json(nullptr)}});
      strides.push_back(c.stride_s());
      all_strides.push_back(c.stride_s());
      stances.push_back(stance);
      steps.push_back(step);
    }
    side["cycles"] = table;
    side["stride_s"] = MeanSd(strides, 1e4);
    side["stance_pct"] = MeanSd(stances, 100);
    side["step_length_m"] = MeanSd(steps, kMetre);
    // Each angle over each cycle, then mean and SD per percent.
    json mean = json::array(), sd = json::array();
    for (const std::vector<double>& series : angles) {
      json m = json::array(), d = json::array();
      for (int p = 0; p < kCyclePoints; ++p) {
        std::vector<double> v;
        for (const GaitCycle& c : cycles[s]) v.push_back(At(time, series, c.strike_s + c.stride_s() * p / (kCyclePoints - 1)));
        const json ms = MeanSd(v, kAngle);
        m.push_back(ms["mean"]);
        d.push_back(ms["sd"].is_null() && !ms["mean"].is_null() ? json(0.0) : ms["sd"]);
      }
      mean.push_back(std::move(m));
      sd.push_back(std::move(d));
    }
    side["mean"] = std::move(mean);
    side["sd"] = std::move(sd);
    sides.push_back(std::move(side));
  }
  const json stride = MeanSd(all_strides, 1e4);
  json gait = {{"source", source},
               {"percent_points", kCyclePoints},
               {"sides", sides},
               {"cadence_steps_per_min", stride["mean"].is_null() ? json(nullptr) : json(Round(120.0 / stride["mean"].get<double>(), 100))}};
  if (source == "detected") gait["method"] = "Zeni et al. 2008: foot strike where the heel is farthest in front of the pelvis, foot off where the toe is farthest behind it (tracked model sensors)";
  else gait["method"] = "the recording's events (foot strike, foot off)";
  return gait;
}

}  // namespace

Model ResolveReportModel(const fs::path& dir, const std::string& model, const std::string& sensors) {
  if (!model.empty()) return LoadModel(model, sensors);
  std::vector<fs::path> candidates{dir / "model.yaml"};
  std::string summary_model;
  if (fs::exists(dir / "summary.json")) {
    const json summary = json::parse(ReadFile(dir / "summary.json"), nullptr, false);
    if (summary.is_object() && summary.contains("data") && summary["data"].is_string()) {
      fs::path data = summary["data"].get<std::string>();
      if (!fs::exists(data) && data.is_relative()) data = dir / data;
      candidates.push_back((fs::is_directory(data) ? data : data.parent_path()) / "model.yaml");
    }
    if (summary.is_object() && summary.contains("model") && summary["model"].is_string()) summary_model = summary["model"].get<std::string>();
  }
  for (const fs::path& c : candidates) {
    if (fs::exists(c)) return LoadModel(c.string(), sensors);
  }
  if (!sensors.empty() && !summary_model.empty()) return LoadModel(summary_model, sensors);
  throw InputError(dir.string() + ": no model.yaml in the run directory or beside its measurements; give --model and --sensors as for `kinefit ik`");
}

json BuildReportData(const ReportInput& in) {
  const Model& model = in.model;
  const fs::path& dir = in.dir;
  json out;
  json notes = json::array();
  out["kinefit_report"] = 1;

  const std::string summary_file = (dir / "summary.json").string();
  if (!fs::exists(dir / "summary.json")) throw InputError(dir.string() + ": not an output directory of `kinefit ik` (it has no summary.json)");
  json summary = json::parse(ReadFile(dir / "summary.json"), nullptr, false);
  if (!summary.is_object()) throw InputError::InFile(summary_file, "not a JSON object (is DIR the output directory of `kinefit ik`?)");
  if (summary.contains("sensors") && summary["sensors"].is_object()) {
    for (const Sensor& s : model.sensors()) {
      if (!summary["sensors"].contains(s.name)) throw InputError::InFile(summary_file, "has no sensor '" + s.name + "': " + MismatchHint(model));
    }
  }
  out["summary"] = summary;
  out["dir"] = dir.string();
  out["title"] = fmt::format("kinefit report: {} ({} solver), {}", model.name(), summary.value("solver", std::string("?")),
                             LastName(dir).empty() ? dir.string() : LastName(dir));
  out["model"] = ModelJson(model);

  // Segment poses: the frames and the time axis of everything else.
  std::vector<double> time;
  FrameWindow window;
  const std::vector<std::vector<Pose>> X = ReadSegmentPoses(dir / "segment_poses.csv", model, in.time_range_s, &time, &window);
  const std::size_t nf = time.size(), nseg = model.segments().size(), nsen = model.sensors().size();
  if (window.count < window.total) {
    notes.push_back(fmt::format("only the frames from {} to {} s of the run (--time-range); the summary's figures are the whole run's",
                                time.front(), time.back()));
  }
  json time_json = ArrayFor(nf);
  for (double t : time) time_json.push_back(Round(t, 1e6));
  out["time_s"] = std::move(time_json);

  // Measurements, matched to the run's frames by time (the run may have resampled); with
  // --lowpass also the raw ones, read again from the file.
  std::optional<Measurements> read, raw;
  const Measurements* data = in.measurements;
  std::vector<int> data_column(nsen, -1);
  std::vector<long> data_frame(nf, -1), raw_frame(nf, -1);
  const std::optional<fs::path> data_path = DataPath(in, summary);
  if (data_path) out["data_path"] = data_path->string();
  const json options = summary.contains("provenance") && summary["provenance"].is_object()
                           ? summary["provenance"].value("options", json::object()) : json::object();
  const double lowpass_hz = options.contains("lowpass_hz") && options["lowpass_hz"].is_number() ? options["lowpass_hz"].get<double>() : 0.0;
  if (data || data_path) {
    try {
      if (data_path && (!data || lowpass_hz > 0.0)) raw.emplace(ReadRunMeasurements(*data_path, options));
      if (!data) {
        data = &read.emplace(lowpass_hz > 0.0 ? *raw : std::move(*raw));
        if (lowpass_hz > 0.0) LowpassMarkers(*read, lowpass_hz);
        else raw.reset();
      }
      if (raw) {
        out["lowpass_hz"] = lowpass_hz;
        for (std::size_t f = 0; f < nf; ++f) raw_frame[f] = NearestFrame(raw->time_s, time[f]);
      }
      int matched = 0;
      for (std::size_t s = 0; s < nsen; ++s) {
        data_column[s] = data->FindSensor(model.sensors()[s].name);
        matched += data_column[s] >= 0;
      }
      for (std::size_t f = 0; f < nf; ++f) data_frame[f] = NearestFrame(data->time_s, time[f]);
      if (matched == 0) notes.push_back("the measurements have none of the model's sensors: measured sensors are not shown");
    } catch (const InputError& e) {
      data = nullptr;
      raw.reset();
      notes.push_back(std::string("measured sensors are not shown: ") + e.what());
    }
  } else {
    notes.push_back("summary.json names no measurements: measured sensors are not shown (give --data)");
  }

  // The 3D view's motion: segment poses and the measured sensors, at every frame up to
  // max_motion_frames, beyond at every step-th (the plots keep every frame).
  const std::size_t max_motion = std::max<std::size_t>(1, in.max_motion_frames);
  const std::size_t step = (nf + max_motion - 1) / max_motion;
  // The 3D view's motion: segment poses and the measured sensors. The page places joint
  // centres and body sensors on their segments itself (model offsets), which halves the
  // page; the bounds cover all of them.
  json seg_poses = json::array(), measured = json::array(), measured_q = json::array();
  Vec3 lo = Vec3::Constant(1e9), hi = Vec3::Constant(-1e9);
  auto grow = [&](const Vec3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  };
  // A segment whose origin follows from its parent's pose and its own orientation (its
  // joint centre shared: no joint translation, no joint gap) stores only its orientation.
  json on_joint = json::array();
  for (std::size_t s = 0; s < nseg; ++s) {
    const int pj = model.segments()[s].parent_joint;
    bool follows = pj >= 0 && model.joints()[static_cast<std::size_t>(pj)].parent >= 0;
    for (std::size_t f = 0; f < nf && follows; ++f) {
      const Joint& j = model.joints()[static_cast<std::size_t>(pj)];
      const Vec3 p = X[f][static_cast<std::size_t>(j.parent)] * j.X_parent_jointP.p - X[f][s].R * j.X_child_jointC.p;
      // Within what segment_poses.csv's 9 significant digits keep (a long walk goes far).
      follows = (p - X[f][s].p).norm() < 1e-7 + 2e-8 * X[f][s].p.norm();
    }
    on_joint.push_back(follows);
    json flat = json::array();
    for (std::size_t f = 0; f < nf; ++f) {
      grow(X[f][s].p);
      if (f % step != 0) continue;
      if (!follows) AppendPoint(flat, X[f][s].p);
      AppendQuat(flat, X[f][s].R);
    }
    seg_poses.push_back(std::move(flat));
  }
  for (std::size_t f = 0; f < nf; ++f) {
    for (const Joint& j : model.joints()) grow(X[f][static_cast<std::size_t>(j.parent)] * j.X_parent_jointP.p);
  }
  json raw_measured = json::array();
  for (std::size_t s = 0; s < nsen; ++s) {
    const Sensor& sensor = model.sensors()[s];
    json mp = json::array(), mq = json::array(), rp = json::array();
    const int raw_column = raw && data_column[s] >= 0 ? raw->FindSensor(sensor.name) : -1;
    for (std::size_t f = 0; f < nf; ++f) {
      grow(X[f][static_cast<std::size_t>(sensor.segment)] * sensor.X_segment_sensor.p);
      const Sample* sample = nullptr;
      if (data && data_column[s] >= 0 && data_frame[f] >= 0) {
        const Sample& x = data->at(static_cast<std::size_t>(data_frame[f]), static_cast<std::size_t>(data_column[s]));
        if (x.valid()) sample = &x;
      }
      // A sensor the data lack shows as missing throughout; one whose data measure less
      // than the model's sensor shows only what the data have.
      const SensorKind data_kind = data && data_column[s] >= 0 ? data->kinds[static_cast<std::size_t>(data_column[s])] : sensor.kind;
      const bool has_p = data && MeasuresPosition(sensor.kind) && MeasuresPosition(data_kind);
      const bool has_q = data && MeasuresOrientation(sensor.kind) && MeasuresOrientation(data_kind);
      if (has_p && sample) grow(sample->p_world);
      if (f % step != 0) continue;
      if (has_p) {
        if (sample) AppendPoint(mp, sample->p_world);
        else AppendNulls(mp, 3);
      }
      if (has_q) {
        if (sample) AppendQuat(mq, sample->R_world);
        else AppendNulls(mq, 4);
      }
      if (has_p && raw_column >= 0) {
        const Sample* x = raw_frame[f] >= 0 ? &raw->at(static_cast<std::size_t>(raw_frame[f]), static_cast<std::size_t>(raw_column)) : nullptr;
        if (x && x->valid()) AppendPoint(rp, x->p_world);
        else AppendNulls(rp, 3);
      }
    }
    raw_measured.push_back(rp.empty() ? json(nullptr) : std::move(rp));
    measured.push_back(mp.empty() ? json(nullptr) : std::move(mp));
    measured_q.push_back(mq.empty() ? json(nullptr) : std::move(mq));
  }
  if (raw) out["motion"]["raw_measured_sensors"] = std::move(raw_measured);
  // What later parts need of the measurements; then they are let go (a 1-hour trial's
  // are hundreds of MB).
  std::vector<json> lowpass_shift(nsen);
  for (std::size_t s = 0; s < nsen; ++s) {
    if (raw && data && data_column[s] >= 0 && MeasuresPosition(model.sensors()[s].kind)) {
      lowpass_shift[s] = LowpassShift(*data, *raw, data_column[s], data_frame, raw_frame);
    }
  }
  const std::vector<TrialEvent> events = data ? data->events : std::vector<TrialEvent>{};
  data = nullptr;
  read.reset();
  raw.reset();
  // Moved, not copied (an initializer list would copy): long series are large.
  json& motion = out["motion"];
  motion["frame_step"] = step;
  motion["segment_poses"] = std::move(seg_poses);
  motion["segment_on_parent_joint"] = std::move(on_joint);
  motion["measured_sensors"] = std::move(measured);
  motion["measured_sensor_quats"] = std::move(measured_q);
  motion["bounds_m"] = json::array({Round(lo.x(), kMetre), Round(lo.y(), kMetre), Round(lo.z(), kMetre), Round(hi.x(), kMetre),
                                    Round(hi.y(), kMetre), Round(hi.z(), kMetre)});

  // Joint angles, and the reference at the same times (unwrapped onto the run's branch so
  // that the curves overlay; the page plots the difference).
  io::NumericTable mot = io::ReadSto(dir / "joint_angles.mot");
  if (mot.time_s.size() != window.total) {
    throw InputError::InFile((dir / "joint_angles.mot").string(), fmt::format("has {} rows, segment_poses.csv {}", mot.time_s.size(), window.total));
  }
  KeepWindow(mot.time_s, window);
  mot.values = mot.values.middleRows(static_cast<Eigen::Index>(window.first), static_cast<Eigen::Index>(nf)).eval();
  // The run's columns: the model's clinical angles or its Bryant angles (ik --angles).
  const AngleColumns clinical = AngleColumnsFor(model, AngleConvention::kClinical);
  const bool is_clinical = clinical.convention == AngleConvention::kClinical && mot.Column(clinical.labels.back()) >= 0;
  const std::vector<std::string> labels = is_clinical ? clinical.labels : CoordinateLabels(model);
  std::optional<io::NumericTable> ref;
  fs::path ref_path = in.reference;
  if (ref_path.empty() && data_path && fs::is_directory(*data_path) && fs::exists(*data_path / "truth.mot")) ref_path = *data_path / "truth.mot";
  if (!ref_path.empty()) {
    if (!in.reference.empty()) {
      ref = io::ReadSto(ref_path);  // asked for: its errors are the caller's
    } else {
      try {
        ref = io::ReadSto(ref_path);
      } catch (const InputError& e) {
        notes.push_back(std::string("the reference motion is not shown: ") + e.what());
      }
    }
  }
  json angle_values = json::array(), ref_values = json::array(), units = json::array();
  std::vector<std::vector<double>> angle_series;  // per label, in the page's units
  int ref_columns = 0;
  for (const std::string& label : labels) {
    const int c = mot.Column(label);
    if (c < 0) throw InputError::InFile((dir / "joint_angles.mot").string(), "has no column '" + label + "': " + MismatchHint(model));
    const bool angle = !IsTranslation(label);
    const double scale = angle && !mot.in_degrees ? kDegPerRad : 1.0;
    units.push_back(angle ? "deg" : "m");
    json values = ArrayFor(nf);
    std::vector<double> mine(nf);
    for (std::size_t f = 0; f < nf; ++f) {
      mine[f] = mot.values(static_cast<Eigen::Index>(f), c) * scale;
      values.push_back(Round(mine[f], angle ? kAngle : kTrack));
    }
    angle_values.push_back(std::move(values));
    angle_series.push_back(mine);
    const int rc = ref ? ReferenceColumn(*ref, label) : -1;
    if (rc < 0) {
      ref_values.push_back(nullptr);
      continue;
    }
    ++ref_columns;
    const double rscale = angle && !ref->in_degrees ? kDegPerRad : 1.0;
    json r = ArrayFor(nf);
    for (std::size_t f = 0; f < nf; ++f) {
      std::optional<double> v = Interpolate(*ref, rc, time[f]);
      if (v && angle) *v = *v * rscale + 360.0 * std::round((mine[f] - *v * rscale) / 360.0);
      r.push_back(NumberOrNull(v, angle ? kAngle : kTrack));
    }
    ref_values.push_back(std::move(r));
  }
  if (ref && ref_columns == 0) notes.push_back("the reference " + ref_path.string() + " has none of the model's coordinates");
  out["angles"] = {{"labels", labels}, {"units", units}};
  out["angles"]["values"] = std::move(angle_values);
  if (ref && ref_columns > 0) {
    out["angles"]["reference"] = std::move(ref_values);
    out["reference_path"] = ref_path.string();
  }

  Csv frames = ReadCsv(dir / "frames.csv");
  KeepRows(frames, window);
  std::vector<bool> unsupported(nf, false);
  for (const char* flag : {"failed", "underdetermined"}) {
    const int c = frames.Column(flag);
    for (std::size_t f = 0; c >= 0 && f < nf && f < frames.rows(); ++f) unsupported[f] = unsupported[f] || frames.Number(f, c).value_or(0.0) != 0.0;
  }
  if (json gait = GaitJson(model, time, X, events, angle_series, unsupported, notes); !gait.is_null()) out["gait"] = std::move(gait);
  if (!in.normal.empty()) {
    out["normal"] = NormalJson(in.normal, kCyclePoints);  // asked for: its errors are the caller's
    if (!out.contains("gait")) notes.push_back("the normative band is not shown: the trial has no whole gait cycle");
  }

  // Per-sensor errors: sensor_errors.csv's empty cells are frames without a sample.
  Csv errors = ReadCsv(dir / "sensor_errors.csv");
  KeepRows(errors, window);
  json sensor_errors = json::array();
  std::vector<int> missing_per_frame(nf, 0);
  for (std::size_t s = 0; s < nsen; ++s) {
    const Sensor& sensor = model.sensors()[s];
    json e = {{"name", sensor.name}, {"kind", std::string(ToString(sensor.kind))},
              {"segment", model.segments()[static_cast<std::size_t>(sensor.segment)].name}};
    const int pc = MeasuresPosition(sensor.kind) ? errors.Column(sensor.name + "_position_error_m") : -1;
    const int oc = MeasuresOrientation(sensor.kind) ? errors.Column(sensor.name + "_orientation_error_deg") : -1;
    if (pc < 0 && oc < 0) throw InputError::InFile(errors.file, "has no column of sensor '" + sensor.name + "': " + MismatchHint(model));
    int missing = 0;
    for (const auto& [col, key, factor, unit] : {std::tuple{pc, "position_mm", 1e3, "mm"}, std::tuple{oc, "orientation_deg", 1.0, "deg"}}) {
      if (col < 0) continue;
      json series = ArrayFor(nf);
      double sum = 0.0, max = 0.0;
      int n = 0;
      for (std::size_t f = 0; f < nf; ++f) {
        const auto v = errors.Number(f, col);
        // Per frame 0.1 mm (a third of the page for markers at 0.01 mm) or 0.01°.
        series.push_back(NumberOrNull(v ? std::optional<double>(*v * factor) : std::nullopt, factor > 1.0 ? 1e1 : kMm));
        if (!v) continue;
        sum += *v * factor;
        max = std::max(max, *v * factor);
        ++n;
      }
      e[key] = series;
      e[std::string("mean_") + unit] = n ? json(Round(sum / n, kMm)) : json(nullptr);
      e[std::string("max_") + unit] = n ? json(Round(max, kMm)) : json(nullptr);
      e["samples"] = std::max(n, e.value("samples", 0));
    }
    // A frame is missing the sensor when none of its columns has a value.
    for (std::size_t f = 0; f < nf; ++f) {
      const bool present = (pc >= 0 && errors.Number(f, pc)) || (oc >= 0 && errors.Number(f, oc));
      if (!present) {
        ++missing;
        ++missing_per_frame[f];
      }
    }
    e["missing_frames"] = missing;
    if (!lowpass_shift[s].is_null()) e["lowpass_shift_mm"] = std::move(lowpass_shift[s]);
    if (summary.contains("sensors") && summary["sensors"].contains(sensor.name)) {
      e["downweighted_frames"] = summary["sensors"][sensor.name].value("downweighted_frames", 0);
    }
    sensor_errors.push_back(std::move(e));
  }
  out["sensor_errors"] = std::move(sensor_errors);

  // Per-frame diagnostics: every column of frames.csv; text columns (termination) as codes.
  json fj = json::object();
  for (std::size_t c = 1; c < frames.header.size(); ++c) {
    const std::string& name = frames.header[c];
    if (!frames.IsText(c)) {
      json series = ArrayFor(nf);
      const bool metres = name.ends_with("_m");
      for (std::size_t f = 0; f < nf; ++f) {
        const auto v = frames.Number(f, static_cast<int>(c));
        series.push_back(NumberOrNull(v ? std::optional<double>(metres ? *v * 1e3 : *v) : std::nullopt, kMm));
      }
      fj[metres ? name.substr(0, name.size() - 2) + "_mm" : name] = series;
    } else {
      std::vector<std::string> names;
      json codes = ArrayFor(nf);
      for (std::size_t f = 0; f < nf; ++f) {
        const std::string& v = frames.text[c][f];
        auto it = std::find(names.begin(), names.end(), v);
        if (it == names.end()) it = names.insert(names.end(), v);
        codes.push_back(it - names.begin());
      }
      fj[name] = {{"names", names}, {"codes", codes}};
    }
  }
  fj["missing_sensors"] = missing_per_frame;
  out["frames"] = std::move(fj);

  // Calibration: shown when the calibration module wrote its file here.
  if (fs::exists(dir / "calibration.json")) {
    const json cal = json::parse(ReadFile(dir / "calibration.json"), nullptr, false);
    if (cal.is_discarded()) notes.push_back("calibration.json is not valid JSON: the calibration section is left out");
    else out["calibration"] = cal;
  }
  out["notes"] = notes;
  return out;
}

}  // namespace kinefit
