#include "kinefit/results/outputs.h"

#include <fmt/format.h>

#include <cmath>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/math/so3.h"
#include "kinefit/math/units.h"
#include "kinefit/results/sinks.h"

namespace kinefit {

namespace {

// nlohmann writes NaN as null: the summary is checked before it is written.
void RequireFiniteJson(const nlohmann::json& j, const std::string& where) {
  if (j.is_number_float() && !std::isfinite(j.get<double>())) {
    throw Error("internal error: summary.json would hold a non-finite number at " + where + "; nothing was written");
  }
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) RequireFiniteJson(it.value(), where + "/" + it.key());
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) RequireFiniteJson(j[i], where + "/" + std::to_string(i));
  }
}

void CheckName(const std::string& name, const char* what, bool whitespace_ok) {
  for (const unsigned char c : name) {
    if (c == ',' || c == '"' || c < 0x20 || c == 0x7f || (!whitespace_ok && c == ' ')) {
      throw InputError(fmt::format("{} name '{}' holds a {} that the output files cannot hold (CSV columns are "
                                   "separated by commas, .mot labels by whitespace): rename it in the model or "
                                   "sensor-set file",
                                   what, name, c == ',' ? "comma" : c == '"' ? "quote" : c == ' ' ? "space" : "control character"));
    }
  }
}

}  // namespace

io::NumericTable AngleTable(const Model& model, const TrackingResult& r, AngleConvention convention) {
  const AngleColumns cols = AngleColumnsFor(model, convention);
  io::NumericTable t;
  t.in_degrees = true;
  t.labels = cols.labels;
  t.time_s = r.time_s;
  t.values.resize(static_cast<Eigen::Index>(r.states.size()), static_cast<Eigen::Index>(cols.labels.size()));
  Eigen::VectorXd row(t.values.cols());
  for (std::size_t f = 0; f < r.states.size(); ++f) {
    CalcAngleRow(model, cols, r.states[f], r.X_world_segment[f], row);
    for (std::size_t k = 0; k < cols.labels.size(); ++k) {
      if (cols.is_angle[k]) row[static_cast<Eigen::Index>(k)] *= kDegPerRad;
    }
    t.values.row(static_cast<Eigen::Index>(f)) = row.transpose();
  }
  return t;
}

std::optional<AngleConvention> ReferenceConvention(const Model& model, const io::NumericTable& reference) {
  for (const AngleConvention c : {AngleConvention::kClinical, AngleConvention::kBryant}) {
    const AngleColumns cols = AngleColumnsFor(model, c);
    for (std::size_t k = 0; k < cols.labels.size(); ++k) {
      if (!cols.of_root[k] && cols.is_angle[k] && reference.Column(cols.labels[k]) >= 0) return c;
    }
  }
  return std::nullopt;
}

AngleComparison::AngleComparison(const Model& model, const io::NumericTable& reference)
    : model_(model),
      ref_(reference),
      columns_(AngleColumnsFor(model, ReferenceConvention(model, reference).value_or(AngleConvention::kBryant))),
      scale_(reference.in_degrees || !reference.HeaderValue("inDegrees") ? 1.0 : kDegPerRad),
      row_(static_cast<Eigen::Index>(columns_.labels.size())) {
  for (std::size_t k = 0; k < columns_.labels.size(); ++k) {  // joint angles only (not the root's, not translations)
    if (columns_.of_root[k] || !columns_.is_angle[k]) continue;
    if (const int col = ref_.Column(columns_.labels[k]); col >= 0) compared_.push_back({k, col});
  }
}

void AngleComparison::Add(double t, const State& state, const std::vector<Pose>& X_world_segment) {
  const io::NumericTable& ref = ref_;
  if (ref.time_s.empty() || t < ref.time_s.front() - 1e-9 || t > ref.time_s.back() + 1e-9) return;
  CalcAngleRow(model_, columns_, state, X_world_segment, row_);
  while (i_ + 1 < ref.time_s.size() && ref.time_s[i_ + 1] <= t) ++i_;
  for (Column& c : compared_) {
    double v = ref.values(static_cast<Eigen::Index>(i_), c.reference);
    if (i_ + 1 < ref.time_s.size() && t > ref.time_s[i_]) {
      const double u = (t - ref.time_s[i_]) / (ref.time_s[i_ + 1] - ref.time_s[i_]);
      v = (1.0 - u) * v + u * ref.values(static_cast<Eigen::Index>(i_ + 1), c.reference);
    }
    const double mine = row_[static_cast<Eigen::Index>(c.k)] * kDegPerRad;
    const double e = std::abs(std::remainder(mine - v * scale_, 360.0));
    c.max_deg = std::max(c.max_deg, e);
    c.sq += e * e;
    ++c.n;
  }
}

AngleErrors AngleComparison::Result() const {
  AngleErrors out;
  for (const Column& c : compared_) {
    if (c.n == 0) continue;
    out.labels.push_back(columns_.labels[c.k]);
    out.max_deg.push_back(c.max_deg);
    out.rms_deg.push_back(std::sqrt(c.sq / c.n));
  }
  if (out.labels.empty()) throw InputError("the reference motion has no joint-angle column of model '" + model_.name() + "'");
  return out;
}

AngleErrors CompareAngles(const Model& model, const TrackingResult& result, const io::NumericTable& ref) {
  AngleComparison compare(model, ref);
  for (std::size_t f = 0; f < result.time_s.size(); ++f) compare.Add(result.time_s[f], result.states[f], result.X_world_segment[f]);
  return compare.Result();
}

void CheckOutputNames(const Model& model) {
  for (const Segment& s : model.segments()) CheckName(s.name, "segment", true);
  for (const Joint& j : model.joints()) CheckName(j.name, "joint", false);
  for (const Sensor& s : model.sensors()) CheckName(s.name, "sensor", true);
}

std::optional<FillPolicy> ParseFillPolicy(std::string_view name) {
  if (name == "hold") return FillPolicy::kHold;
  if (name == "nan") return FillPolicy::kNaN;
  return std::nullopt;
}

std::string ProvenanceComment(const RunInfo& info) {
  return "# kinefit run " + (info.run_id.empty() ? std::string("-") : info.run_id) + "; provenance: " + info.provenance.dump() + "\n";
}

TrackingSummary SummaryOf(const TrackingResult& r) {
  return {r.solver, StatsOf(r), r.warnings, r.doubts, r.compute_s};
}

nlohmann::json SummaryJson(const Model& model, const TrackingSummary& r, const RunInfo& info, const AngleErrors* truth) {
  nlohmann::json j;
  const TrackingStats& st = r.stats;
  const std::size_t nf = st.frames;
  j["run_id"] = info.run_id;
  j["model"] = info.model_name;
  j["data"] = info.data_path;
  j["solver"] = r.solver;
  j["frames"] = nf;
  j["rate_hz"] = info.rate_hz;
  j["duration_s"] = info.duration_s;
  j["compute_s"] = r.compute_s;
  j["time_factor"] = info.duration_s > 0.0 ? r.compute_s / info.duration_s : 0.0;
  j["iterations_mean"] = nf ? st.iterations_sum / static_cast<double>(nf) : 0.0;
  j["iterations_max"] = st.iterations_max;
  j["solve_us_mean"] = nf ? st.solve_us_sum / static_cast<double>(nf) : 0.0;
  j["solve_us_median"] = st.solve_us.Median();  // within 0.5 % (ik/tracker.h)
  j["failed_frames"] = st.failed;
  j["poor_frames"] = st.poor;
  j["reinitialised_frames"] = st.reinitialised;
  j["underdetermined_frames"] = st.underdetermined;
  j["budget_missed_frames"] = st.budget_missed;
  j["fill"] = info.fill == FillPolicy::kNaN ? "nan" : "hold";  // of the frames flagged `filled` in frames.csv
  nlohmann::json sensors = nlohmann::json::object();
  for (std::size_t s = 0; s < model.sensors().size(); ++s) {
    const SensorStats& ss = st.sensors[s];
    nlohmann::json x;
    x["type"] = std::string(ToString(model.sensors()[s].kind));
    x["frames"] = std::max(ss.n_pos, ss.n_rot);
    if (ss.n_pos) {
      x["mean_error_m"] = ss.mean_m;
      x["max_error_m"] = ss.max_m;
    }
    if (ss.n_rot) {
      x["mean_error_deg"] = ss.mean_deg;
      x["max_error_deg"] = ss.max_deg;
    }
    x["downweighted_frames"] = ss.downweighted;
    sensors[model.sensors()[s].name] = x;
  }
  j["sensors"] = sensors;
  if (truth) {
    nlohmann::json joints = nlohmann::json::object();
    for (std::size_t k = 0; k < truth->labels.size(); ++k) {
      joints[truth->labels[k]] = {{"angle_error_max_deg", truth->max_deg[k]}, {"angle_error_rms_deg", truth->rms_deg[k]}};
    }
    j["joints"] = joints;
  }
  j["warnings"] = r.warnings;
  j["doubts"] = r.doubts;
  j["provenance"] = info.provenance;
  for (const auto& [key, value] : info.sections.items()) j[key] = value;
  if (r.interrupted) j["interrupted"] = true;
  return j;
}

nlohmann::json SummaryJson(const Model& model, const TrackingResult& r, const RunInfo& info, const AngleErrors* truth) {
  return SummaryJson(model, SummaryOf(r), info, truth);
}

void WriteSummaryJson(const std::filesystem::path& path, const nlohmann::json& summary) {
  RequireFiniteJson(summary, "");
  WriteFileAtomic(path, summary.dump(2) + "\n");
}

std::vector<std::filesystem::path> WriteTrackingOutputs(const std::filesystem::path& dir, const Model& model,
                                                        const TrackingResult& r, const RunInfo& info,
                                                        const AngleErrors* truth) {
  TrackingSink sink(dir, model, info);
  const auto ns = static_cast<std::size_t>(r.position_error_m.cols());
  std::vector<double> pos(ns), rot(ns);
  for (std::size_t f = 0; f < r.frames.size(); ++f) {
    for (std::size_t s = 0; s < ns; ++s) {
      const auto fi = static_cast<Eigen::Index>(f), si = static_cast<Eigen::Index>(s);
      pos[s] = r.position_error_m(fi, si);
      rot[s] = r.orientation_error_rad(fi, si);
    }
    sink.Add(r.frames[f], r.states[f], r.X_world_segment[f], pos, rot);
  }
  return sink.Finish(SummaryOf(r), info, truth);
}

std::string FormatTrackingSummary(const Model& model, const TrackingSummary& r, const RunInfo& info,
                                  const AngleErrors* truth) {
  const TrackingStats& st = r.stats;
  const nlohmann::json j = SummaryJson(model, r, info, truth);
  std::string out = fmt::format(
      "IK ({} solver): {} frames, {:.2f} s of motion at {:g} Hz, computed in {:.4f} s: time factor {:.2e}\n"
      "iterations per frame: mean {:.2f}, max {}; solve time per frame: median {:.1f} us\n"
      "failed frames: {}, poorly fitting: {}, re-initialised: {}, under-determined: {}\n",
      r.solver, st.frames, info.duration_s, info.rate_hz, r.compute_s, j["time_factor"].get<double>(),
      j["iterations_mean"].get<double>(), j["iterations_max"].get<int>(), j["solve_us_median"].get<double>(),
      st.failed, st.poor, st.reinitialised, st.underdetermined);
  out += fmt::format("\n{:<12} {:>14} {:>13} {:>14} {:>13}\n", "sensor", "mean error mm", "max error mm", "mean error deg",
                     "max error deg");
  for (std::size_t s = 0; s < model.sensors().size(); ++s) {
    const SensorStats& ss = st.sensors[s];
    out += fmt::format("{:<12} {:>14} {:>13} {:>14} {:>13}\n", model.sensors()[s].name,
                       ss.n_pos ? fmt::format("{:.4f}", ss.mean_m * 1e3) : "-", ss.n_pos ? fmt::format("{:.4f}", ss.max_m * 1e3) : "-",
                       ss.n_rot ? fmt::format("{:.4f}", ss.mean_deg) : "-", ss.n_rot ? fmt::format("{:.4f}", ss.max_deg) : "-");
  }
  if (truth) {
    // Clinical columns: flexion, adduction, rotation; Bryant: the axes 1, 2, 3.
    const bool bryant = !truth->labels.empty() && truth->labels[0].ends_with("_1");
    const auto head = [&](const char* what, int k) {
      static constexpr const char* kClinicalAxes[] = {"flex", "add", "rot"};
      return fmt::format("{} {}", what, bryant ? std::to_string(k + 1) : kClinicalAxes[k]);
    };
    out += fmt::format("\njoint-angle error vs reference (deg):\n{:<10} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}\n", "joint",
                       head("rms", 0), head("rms", 1), head("rms", 2), head("max", 0), head("max", 1), head("max", 2));
    for (std::size_t k = 0; k + 2 < truth->labels.size(); k += 3) {
      // "hip_flexion_r" → "hip_r", "RKnee_1" → "RKnee".
      const std::string& l = truth->labels[k];
      const bool sided = l.size() > 2 && (l.ends_with("_r") || l.ends_with("_l"));
      const std::string joint = l.substr(0, l.find('_')) + (sided ? l.substr(l.size() - 2) : "");
      out += fmt::format("{:<10} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f}\n", joint, truth->rms_deg[k],
                         truth->rms_deg[k + 1], truth->rms_deg[k + 2], truth->max_deg[k], truth->max_deg[k + 1],
                         truth->max_deg[k + 2]);
    }
  }
  for (const auto& w : r.warnings) out += "warning: " + w + "\n";
  return out;
}

std::string FormatTrackingSummary(const Model& model, const TrackingResult& r, const RunInfo& info,
                                  const AngleErrors* truth) {
  return FormatTrackingSummary(model, SummaryOf(r), info, truth);
}

}  // namespace kinefit
