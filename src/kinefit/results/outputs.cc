#include "kinefit/results/outputs.h"

#include <fmt/format.h>

#include <cmath>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/math/so3.h"
#include "kinefit/math/units.h"

namespace kinefit {

namespace {

struct SensorStats {
  double mean_m = 0, max_m = 0, mean_deg = 0, max_deg = 0;
  int n_pos = 0, n_rot = 0;
};

std::vector<SensorStats> Stats(const TrackingResult& r) {
  const auto ns = r.position_error_m.cols();
  std::vector<SensorStats> out(static_cast<std::size_t>(ns));
  for (Eigen::Index s = 0; s < ns; ++s) {
    SensorStats& st = out[static_cast<std::size_t>(s)];
    for (Eigen::Index f = 0; f < r.position_error_m.rows(); ++f) {
      const double e = r.position_error_m(f, s);
      if (e >= 0.0) {
        st.mean_m += e;
        st.max_m = std::max(st.max_m, e);
        ++st.n_pos;
      }
      const double o = r.orientation_error_rad(f, s);
      if (o >= 0.0) {
        st.mean_deg += o * kDegPerRad;
        st.max_deg = std::max(st.max_deg, o * kDegPerRad);
        ++st.n_rot;
      }
    }
    if (st.n_pos) st.mean_m /= st.n_pos;
    if (st.n_rot) st.mean_deg /= st.n_rot;
  }
  return out;
}

std::string Cell(double v) { return v >= 0.0 ? fmt::format("{:.9g}", v) : std::string(); }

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

AngleErrors CompareAngles(const Model& model, const TrackingResult& result, const io::NumericTable& ref) {
  AngleErrors out;
  const AngleConvention convention = ReferenceConvention(model, ref).value_or(AngleConvention::kBryant);
  const AngleColumns cols = AngleColumnsFor(model, convention);
  const io::NumericTable mine = AngleTable(model, result, convention);
  const double scale = ref.in_degrees || !ref.HeaderValue("inDegrees") ? 1.0 : kDegPerRad;
  for (std::size_t k = 0; k < cols.labels.size(); ++k) {  // joint angles only (not the root's, not translations)
    if (cols.of_root[k] || !cols.is_angle[k]) continue;
    const int col = ref.Column(cols.labels[k]);
    if (col < 0) continue;
    double max_e = 0.0, sq = 0.0;
    int n = 0;
    std::size_t i = 0;
    for (std::size_t f = 0; f < result.time_s.size(); ++f) {
      const double t = result.time_s[f];
      if (t < ref.time_s.front() - 1e-9 || t > ref.time_s.back() + 1e-9) continue;
      while (i + 1 < ref.time_s.size() && ref.time_s[i + 1] <= t) ++i;
      double v = ref.values(static_cast<Eigen::Index>(i), col);
      if (i + 1 < ref.time_s.size() && t > ref.time_s[i]) {
        const double u = (t - ref.time_s[i]) / (ref.time_s[i + 1] - ref.time_s[i]);
        v = (1.0 - u) * v + u * ref.values(static_cast<Eigen::Index>(i + 1), col);
      }
      const double e = std::abs(std::remainder(mine.values(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(k)) - v * scale, 360.0));
      max_e = std::max(max_e, e);
      sq += e * e;
      ++n;
    }
    if (n == 0) continue;
    out.labels.push_back(cols.labels[k]);
    out.max_deg.push_back(max_e);
    out.rms_deg.push_back(std::sqrt(sq / n));
  }
  if (out.labels.empty()) throw InputError("the reference motion has no joint-angle column of model '" + model.name() + "'");
  return out;
}

void CheckOutputNames(const Model& model) {
  for (const Segment& s : model.segments()) CheckName(s.name, "segment", true);
  for (const Joint& j : model.joints()) CheckName(j.name, "joint", false);
  for (const Sensor& s : model.sensors()) CheckName(s.name, "sensor", true);
}

nlohmann::json SummaryJson(const Model& model, const TrackingResult& r, const RunInfo& info, const AngleErrors* truth) {
  nlohmann::json j;
  const std::size_t nf = r.frames.size();
  j["run_id"] = info.run_id;
  j["model"] = info.model_name;
  j["data"] = info.data_path;
  j["solver"] = r.solver;
  j["frames"] = nf;
  j["rate_hz"] = info.rate_hz;
  j["duration_s"] = info.duration_s;
  j["compute_s"] = r.compute_s;
  j["time_factor"] = info.duration_s > 0.0 ? r.compute_s / info.duration_s : 0.0;
  double it_sum = 0.0, us_sum = 0.0;
  int it_max = 0, budget_missed = 0;
  std::vector<double> us;
  for (const FrameResult& f : r.frames) {
    it_sum += f.report.iterations;
    it_max = std::max(it_max, f.report.iterations);
    us_sum += f.solve_us;
    us.push_back(f.solve_us);
    budget_missed += !f.met_budget;
  }
  std::sort(us.begin(), us.end());
  j["iterations_mean"] = nf ? it_sum / static_cast<double>(nf) : 0.0;
  j["iterations_max"] = it_max;
  j["solve_us_mean"] = nf ? us_sum / static_cast<double>(nf) : 0.0;
  j["solve_us_median"] = nf ? us[nf / 2] : 0.0;
  j["failed_frames"] = r.failed_frames;
  j["poor_frames"] = r.poor_frames;
  j["reinitialised_frames"] = r.reinitialised_frames;
  j["underdetermined_frames"] = r.underdetermined_frames;
  j["budget_missed_frames"] = budget_missed;
  const auto stats = Stats(r);
  nlohmann::json sensors = nlohmann::json::object();
  for (std::size_t s = 0; s < model.sensors().size(); ++s) {
    nlohmann::json x;
    x["type"] = std::string(ToString(model.sensors()[s].kind));
    x["frames"] = std::max(stats[s].n_pos, stats[s].n_rot);
    if (stats[s].n_pos) {
      x["mean_error_m"] = stats[s].mean_m;
      x["max_error_m"] = stats[s].max_m;
    }
    if (stats[s].n_rot) {
      x["mean_error_deg"] = stats[s].mean_deg;
      x["max_error_deg"] = stats[s].max_deg;
    }
    int down = 0;
    for (std::size_t f = 0; f < nf; ++f) down += r.downweighted[f][s];
    x["downweighted_frames"] = down;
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
  return j;
}

std::vector<std::filesystem::path> WriteTrackingOutputs(const std::filesystem::path& dir, const Model& model,
                                                        const TrackingResult& r, const RunInfo& info,
                                                        const AngleErrors* truth) {
  std::vector<std::filesystem::path> written;
  const std::size_t nf = r.frames.size();

  io::NumericTable mot = AngleTable(model, r, info.angles);
  mot.name = "kinefit joint angles";
  if (!info.run_id.empty()) mot.header.emplace_back("kinefit_run", info.run_id);
  mot.header.emplace_back("kinefit_angles", std::string(ToString(AngleColumnsFor(model, info.angles).convention)));
  const std::vector<std::string>& labels = mot.labels;
  for (const auto& [key, value] : info.provenance.items()) {
    mot.header.emplace_back("kinefit_" + key, value.is_string() ? value.get<std::string>() : value.dump());
  }
  io::WriteSto(dir / "joint_angles.mot", mot);
  written.push_back(dir / "joint_angles.mot");

  std::string csv = "time";
  for (const auto& l : labels) csv += "," + l;
  csv += "\n";
  for (std::size_t f = 0; f < nf; ++f) {
    csv += fmt::format("{:.10g}", r.time_s[f]);
    for (Eigen::Index k = 0; k < mot.values.cols(); ++k) csv += fmt::format(",{:.10g}", mot.values(static_cast<Eigen::Index>(f), k));
    csv += "\n";
  }
  WriteFileAtomic(dir / "joint_angles.csv", csv);
  written.push_back(dir / "joint_angles.csv");

  std::string poses = "time";
  for (const Segment& s : model.segments()) poses += fmt::format(",{0}_x,{0}_y,{0}_z,{0}_qw,{0}_qx,{0}_qy,{0}_qz", s.name);
  poses += "\n";
  for (std::size_t f = 0; f < nf; ++f) {
    poses += fmt::format("{:.10g}", r.time_s[f]);
    for (const Pose& X : r.X_world_segment[f]) {
      const Quat q = QuatFromMatrix(X.R);
      poses += fmt::format(",{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}", X.p.x(), X.p.y(), X.p.z(), q.w(), q.x(), q.y(), q.z());
    }
    poses += "\n";
  }
  WriteFileAtomic(dir / "segment_poses.csv", poses);
  written.push_back(dir / "segment_poses.csv");

  std::string errors = "time";
  for (const Sensor& s : model.sensors()) {
    if (MeasuresPosition(s.kind)) errors += "," + s.name + "_position_error_m";
    if (MeasuresOrientation(s.kind)) errors += "," + s.name + "_orientation_error_deg";
  }
  errors += "\n";
  for (std::size_t f = 0; f < nf; ++f) {
    errors += fmt::format("{:.10g}", r.time_s[f]);
    for (std::size_t s = 0; s < model.sensors().size(); ++s) {
      const auto fi = static_cast<Eigen::Index>(f), si = static_cast<Eigen::Index>(s);
      if (MeasuresPosition(model.sensors()[s].kind)) errors += "," + Cell(r.position_error_m(fi, si));
      if (MeasuresOrientation(model.sensors()[s].kind)) {
        const double o = r.orientation_error_rad(fi, si);
        errors += "," + Cell(o >= 0.0 ? o * kDegPerRad : -1.0);
      }
    }
    errors += "\n";
  }
  WriteFileAtomic(dir / "sensor_errors.csv", errors);
  written.push_back(dir / "sensor_errors.csv");

  std::string frames =
      "time,iterations,termination,cost,residual_rms_m,max_position_error_m,max_orientation_error_deg,max_joint_gap_m,"
      "solve_us,met_budget,reinitialised,failed,poor,underdetermined,gap_filled,downweighted\n";
  for (std::size_t f = 0; f < nf; ++f) {
    const FrameResult& x = r.frames[f];
    frames += fmt::format("{:.10g},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.3f},{:d},{:d},{:d},{:d},{:d},{:d},{}\n", x.time_s,
                          x.report.iterations, ToString(x.report.termination), x.report.cost, x.report.residual_rms_m,
                          x.report.max_position_error_m, x.report.max_orientation_error_rad * kDegPerRad,
                          x.report.max_joint_gap_m, x.solve_us, x.met_budget, x.reinitialised, x.failed,
                          x.poor, x.underdetermined, x.gap_filled, x.report.num_downweighted);
  }
  WriteFileAtomic(dir / "frames.csv", frames);
  written.push_back(dir / "frames.csv");

  const nlohmann::json summary = SummaryJson(model, r, info, truth);
  RequireFiniteJson(summary, "");
  WriteFileAtomic(dir / "summary.json", summary.dump(2) + "\n");
  written.push_back(dir / "summary.json");
  return written;
}

std::string FormatTrackingSummary(const Model& model, const TrackingResult& r, const RunInfo& info,
                                  const AngleErrors* truth) {
  const nlohmann::json j = SummaryJson(model, r, info, truth);
  std::string out = fmt::format(
      "IK ({} solver): {} frames, {:.2f} s of motion at {:g} Hz, computed in {:.4f} s: time factor {:.2e}\n"
      "iterations per frame: mean {:.2f}, max {}; solve time per frame: median {:.1f} us\n"
      "failed frames: {}, poorly fitting: {}, re-initialised: {}, under-determined: {}\n",
      r.solver, r.frames.size(), info.duration_s, info.rate_hz, r.compute_s, j["time_factor"].get<double>(),
      j["iterations_mean"].get<double>(), j["iterations_max"].get<int>(), j["solve_us_median"].get<double>(),
      r.failed_frames, r.poor_frames, r.reinitialised_frames, r.underdetermined_frames);
  out += fmt::format("\n{:<12} {:>14} {:>13} {:>14} {:>13}\n", "sensor", "mean error mm", "max error mm", "mean error deg",
                     "max error deg");
  const auto stats = Stats(r);
  for (std::size_t s = 0; s < model.sensors().size(); ++s) {
    const SensorStats& st = stats[s];
    out += fmt::format("{:<12} {:>14} {:>13} {:>14} {:>13}\n", model.sensors()[s].name,
                       st.n_pos ? fmt::format("{:.4f}", st.mean_m * 1e3) : "-", st.n_pos ? fmt::format("{:.4f}", st.max_m * 1e3) : "-",
                       st.n_rot ? fmt::format("{:.4f}", st.mean_deg) : "-", st.n_rot ? fmt::format("{:.4f}", st.max_deg) : "-");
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

}  // namespace kinefit
