#include "kinefit/opensim/ik_tool.h"

#include <chrono>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <nlohmann/json.hpp>

#include "kinefit/common/error.h"
#include "kinefit/ik/lm_solver.h"
#include "kinefit/ik/tracking.h"
#include "kinefit/io/sto.h"
#include "kinefit/io/trc.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/opensim/coordinate_file.h"
#include "kinefit/opensim/ik_outputs.h"

namespace kinefit::opensim {
namespace {

// σ0 of the LM cost: any scale works (the optimum does not depend on it); 1 mm keeps the
// solver's convergence tests in their documented units.
constexpr double kSigma0M = 1e-3;
constexpr double kTimeSlackS = 1e-9;  // frame times are printed decimals

void RequireFile(const std::filesystem::path& p, const std::string& what, const IkSetup* setup, const std::string& field) {
  if (std::filesystem::is_regular_file(p)) return;
  std::string where;
  if (setup != nullptr) {
    const auto line = setup->lines.find(field);
    where = setup->file + ":" + (line != setup->lines.end() ? std::to_string(line->second) : "?") + ": <" + field + ">: ";
  }
  throw InputError(where + what + " '" + p.string() + "' does not exist: check the path (relative paths are taken from " +
                   (setup != nullptr ? "the setup file's folder" : "the current folder") + ")");
}

// A used marker: name and OpenSim weight.
struct MarkerUse {
  std::string name;
  double weight;
};

// The model with only the markers in use as sensors, and each coordinate task as a soft
// lock (stiffness w·reference: the solver's lock weight is then √w/σ0).
// The coordinate file of from_file tasks, when the setup has one.
struct CoordinateFile {
  io::NumericTable table;
  std::string file;
};

IkProblem Assemble(OsimModel om, const io::MarkerTable& trc, const std::vector<MarkerUse>& markers,
                   const std::vector<IkCoordinateTask>& tasks, const CoordinateFile* coordinate_file, double t0, double t1,
                   const std::string& trc_file) {
  IkProblem p;
  p.warnings = om.warnings;
  ModelSpec spec = om.spec;
  spec.sensors.clear();
  std::vector<int> columns;
  for (const MarkerUse& m : markers) {
    const auto it = std::find_if(om.spec.sensors.begin(), om.spec.sensors.end(), [&](const SensorSpec& s) { return s.name == m.name; });
    const int c = trc.MarkerIndex(m.name);
    if (it == om.spec.sensors.end() || c < 0 || !(m.weight > 0.0)) continue;
    spec.sensors.push_back(*it);
    columns.push_back(c);
    p.marker_weight.push_back(m.weight);
  }
  if (spec.sensors.empty()) throw InputError::InFile(trc_file, "no marker of the model has data in this file: the IK has nothing to fit");
  const Model plain = BuildModel(spec);
  LmOptions reference;
  for (const IkCoordinateTask& t : tasks) {
    if (!t.apply || !(t.weight > 0.0)) continue;
    const int c = plain.FindCoordinate(t.name);
    if (c < 0) {
      p.warnings.push_back("coordinate task '" + t.name + "' names no coordinate of the model: ignored");
      continue;
    }
    const Coordinate& coord = plain.coordinates()[static_cast<std::size_t>(c)];
    if (coord.locked) continue;  // OpenSim holds a locked coordinate; its task has no effect
    if (t.value_type == CoordinateValueType::kFromFile && coordinate_file == nullptr) {
      throw InputError("coordinate task '" + t.name + "' (line " + std::to_string(t.line) +
                       ") takes its value from_file but no <coordinate_file> is given: give one, or use default_value "
                       "or manual_value");
    }
    const double value = t.value_type == CoordinateValueType::kManualValue ? t.value : coord.default_value;
    LockSpec lock;
    lock.coordinate = t.name;
    lock.stiffness = t.weight * reference.lock_reference_stiffness;
    lock.angle_rad = value;
    spec.locks.push_back(lock);
    IkCoordinateTarget target{c, static_cast<int>(spec.locks.size()) - 1, t.weight, value, {}};
    if (t.value_type == CoordinateValueType::kFromFile) target.values.push_back(NAN);  // filled below, per frame
    p.coordinate_targets.push_back(std::move(target));
  }
  p.model = BuildModel(spec);
  p.osim = std::move(om);
  p.marker_file = trc_file;

  Measurements& d = p.data;
  for (const SensorSpec& s : spec.sensors) {
    d.sensor_names.push_back(s.name);
    d.kinds.push_back(SensorKind::kPosition);
  }
  for (int f = 0; f < trc.num_frames(); ++f) {
    // OpenSim times frames by the data rate (the file's times are rounded: 0.017, ...).
    const double t = trc.data_rate_hz > 0 ? trc.time_s[0] + f / trc.data_rate_hz : trc.time_s[static_cast<std::size_t>(f)];
    if (t < t0 - kTimeSlackS || t > t1 + kTimeSlackS) continue;
    d.time_s.push_back(t);
    for (int c : columns) {
      Sample s;
      s.p_world = trc.xyz_m.row(f).segment<3>(3 * c).transpose();
      s.quality = s.p_world.allFinite() ? 1.0 : 0.0;  // OpenSim drops a missing marker from that frame
      if (!s.p_world.allFinite()) s.p_world.setZero();
      d.samples.push_back(s);
    }
  }
  if (d.time_s.empty()) {
    throw InputError::InFile(trc_file, "no frame lies in the time range [" + std::to_string(t0) + ", " + std::to_string(t1) +
                                           "] s: give a range within the data's times");
  }
  for (IkCoordinateTarget& t : p.coordinate_targets) {
    if (t.values.empty()) continue;
    const std::string& name = p.model.coordinates()[static_cast<std::size_t>(t.coordinate)].name;
    const auto it = std::find_if(p.osim.coordinates.begin(), p.osim.coordinates.end(), [&](const OsimCoordinate& c) { return c.name == name; });
    t.values = CoordinateFileValues(coordinate_file->table, coordinate_file->file, *it, d.time_s);
  }
  return p;
}

}  // namespace

IkProblem BuildIkProblem(const IkSetup& setup, const ToolOverrides& o) {
  const bool model_given = !o.model_file.empty(), data_given = !o.data_file.empty();
  const auto model_file = model_given ? o.model_file : setup.model_file;
  const auto marker_file = data_given ? o.data_file : setup.marker_file;
  if (model_file.empty()) throw InputError(setup.file + ": the setup has no <model_file>: give one, or --model");
  if (marker_file.empty()) throw InputError(setup.file + ": the setup has no <marker_file>: give one, or --data");
  RequireFile(model_file, "model file", model_given ? nullptr : &setup, "model_file");
  RequireFile(marker_file, "marker file", data_given ? nullptr : &setup, "marker_file");
  std::vector<MarkerUse> markers;
  for (const IkMarkerTask& t : setup.marker_tasks) {
    if (t.apply) markers.push_back({t.name, t.weight});
  }
  const auto range = o.time_range_s.value_or(std::array<double, 2>{setup.t_begin_s, setup.t_end_s});
  std::optional<CoordinateFile> coordinates;
  const auto& coordinate_file = setup.coordinate_file;
  const bool from_file = std::any_of(setup.coordinate_tasks.begin(), setup.coordinate_tasks.end(), [](const IkCoordinateTask& t) {
    return t.apply && t.value_type == CoordinateValueType::kFromFile;
  });
  if (from_file && !coordinate_file.empty()) {
    RequireFile(coordinate_file, "coordinate file", &setup, "coordinate_file");
    coordinates = CoordinateFile{io::ReadSto(coordinate_file), coordinate_file.string()};
  }
  IkProblem p = Assemble(ReadOsim(model_file.string()), io::ReadTrc(marker_file), markers, setup.coordinate_tasks,
                         coordinates ? &*coordinates : nullptr, range[0], range[1], marker_file.string());
  if (auto note = ConstraintWeightNote(setup, p.model.couplers().size())) p.warnings.push_back(std::move(*note));
  return p;
}

IkProblem BuildIkProblem(const std::filesystem::path& model_file, const std::filesystem::path& marker_file,
                         std::optional<std::array<double, 2>> time_range_s) {
  RequireFile(model_file, "model file", nullptr, "");
  RequireFile(marker_file, "marker file", nullptr, "");
  OsimModel om = ReadOsim(model_file.string());
  std::vector<MarkerUse> markers;
  for (const SensorSpec& s : om.spec.sensors) markers.push_back({s.name, 1.0});
  const auto range = time_range_s.value_or(std::array<double, 2>{-INFINITY, INFINITY});
  return Assemble(std::move(om), io::ReadTrc(marker_file), markers, {}, nullptr, range[0], range[1], marker_file.string());
}

namespace {

// OpenSim's objective from the segment poses of `state` (the solver returns them, so the
// frame loop needs no forward kinematics of its own).
double ObjectiveAt(const IkProblem& p, std::size_t frame, const State& state, std::span<const Pose> X_world_segment) {
  double cost = 0.0;
  for (std::size_t s = 0; s < p.marker_weight.size(); ++s) {
    const Sample& sample = p.data.at(frame, s);
    if (!sample.valid()) continue;
    const Sensor& sensor = p.model.sensors()[s];
    cost += p.marker_weight[s] * (X_world_segment[sensor.segment] * sensor.X_segment_sensor.p - sample.p_world).squaredNorm();
  }
  for (const IkCoordinateTarget& t : p.coordinate_targets) {
    const double e = CoordinateValue(p.model, state, t.coordinate) - t.Target(frame);
    cost += t.weight * e * e;
  }
  return cost;
}

}  // namespace

double OpenSimObjective(const IkProblem& p, std::size_t frame, const State& state, KinematicsData& kd) {
  CalcForwardKinematics(p.model, state, kd);
  return ObjectiveAt(p, frame, state, kd.X_world_segment);
}

IkToolResult SolveIkProblem(const IkProblem& p, const IkSolveOptions& options) {
  LmOptions o;
  for (double w : p.marker_weight) o.position_sigma_m.push_back(kSigma0M / std::sqrt(w));
  o.default_position_sigma_m = kSigma0M;
  o.step_tolerance = options.step_tolerance;
  o.cost_tolerance = 0.0;
  o.predicted_tolerance = options.objective_tolerance_m2 / (kSigma0M * kSigma0M);  // the LM cost is objective / σ0²
  o.max_iterations = options.max_iterations;
  o.prior_sigma = 1e12;  // OpenSim has no prior: a missing marker only drops out
  LmSolver solver(p.model, o);
  const std::size_t nf = p.data.num_frames(), ns = p.data.num_sensors();
  std::vector<Pose> X(p.model.segments().size());
  State state = InitialPostureFromSensors(p.model, std::span(p.data.samples).first(ns), State::Reference(p.model));
  solver.Reset(state);
  IkToolResult r{std::vector<State>(nf, state), std::vector<double>(nf), std::vector<double>(nf),
                 std::vector<FrameReport>(nf), 0};  // no allocation below
  std::vector<double> lock_targets(p.model.locks().size(), NAN);
  for (std::size_t f = 0; f < nf; ++f) {
    const auto t_start = std::chrono::steady_clock::now();
    for (const IkCoordinateTarget& t : p.coordinate_targets) lock_targets[static_cast<std::size_t>(t.lock)] = t.Target(f);
    const FrameReport rep =
        solver.Solve({p.data.time_s[f], std::span(p.data.samples).subspan(f * ns, ns), lock_targets}, state, X);
    r.solve_us[f] = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t_start).count();
    if (rep.termination != Termination::kConverged) ++r.not_converged;
    r.reports[f] = rep;
    r.states[f] = state;
    r.objective[f] = ObjectiveAt(p, f, state, X);
  }
  return r;
}

Eigen::MatrixXd OsimCoordinateValues(const OsimModel& osim, const Model& model, const std::vector<State>& states) {
  Eigen::MatrixXd q(static_cast<Eigen::Index>(states.size()), static_cast<Eigen::Index>(osim.coordinates.size()));
  for (std::size_t c = 0; c < osim.coordinates.size(); ++c) {
    const int mc = model.FindCoordinate(osim.coordinates[c].name);
    for (std::size_t f = 0; f < states.size(); ++f) {
      q(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(c)) = CoordinateValue(model, states[f], mc);
    }
  }
  return q;
}

Eigen::MatrixXd OsimCoordinateValues(const IkProblem& p, const IkToolResult& r) { return OsimCoordinateValues(p.osim, p.model, r.states); }

TrackingResult ToTrackingResult(const IkProblem& p, const IkToolResult& r) {
  const std::size_t nf = r.states.size(), ns = p.data.num_sensors();
  TrackingResult t;
  t.solver = "lm (OpenSim's objective)";
  t.time_s = p.data.time_s;
  t.states = r.states;
  t.frames.resize(nf);
  t.position_error_m = Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(nf), static_cast<Eigen::Index>(ns), -1.0);
  t.orientation_error_rad = t.position_error_m;
  t.downweighted.assign(nf, std::vector<bool>(ns, false));
  KinematicsData kd(p.model);
  for (std::size_t f = 0; f < nf; ++f) {
    CalcForwardKinematics(p.model, r.states[f], kd);
    t.X_world_segment.push_back(kd.X_world_segment);
    FrameResult& fr = t.frames[f];
    fr.time_s = p.data.time_s[f];
    fr.report = r.reports[f];
    fr.solve_us = r.solve_us[f];
    for (std::size_t s = 0; s < ns; ++s) {
      const Sample& m = p.data.at(f, s);
      if (!m.valid()) continue;
      t.position_error_m(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(s)) =
          (SensorPose(p.model, kd, static_cast<int>(s)).p - m.p_world).norm();
    }
    t.compute_s += r.solve_us[f] * 1e-6;
  }
  t.warnings = p.warnings;
  if (r.not_converged > 0) {
    t.warnings.push_back(std::to_string(r.not_converged) + " frames stopped at the iteration cap before converging");
  }
  return t;
}

nlohmann::json IkToolSummary(const IkProblem& p, const IkToolResult& r) {
  const std::size_t nf = r.states.size(), ns = p.data.num_sensors();
  const double n = static_cast<double>(std::max<std::size_t>(nf, 1));
  double rms = 0.0, iterations = 0.0;
  for (std::size_t f = 0; f < nf; ++f) {
    rms += r.reports[f].residual_rms_m;
    iterations += r.reports[f].iterations;
  }
  nlohmann::json j;
  j["model"] = p.osim.file;
  j["frames"] = nf;
  j["markers"] = ns;
  j["coordinate_tasks"] = p.coordinate_targets.size();
  j["objective_mean_m2"] = std::accumulate(r.objective.begin(), r.objective.end(), 0.0) / n;
  j["marker_rms_mean_m"] = rms / n;
  j["iterations_mean"] = iterations / n;
  j["solve_us_mean"] = std::accumulate(r.solve_us.begin(), r.solve_us.end(), 0.0) / n;
  j["frames_not_converged"] = r.not_converged;
  return j;
}

std::vector<std::filesystem::path> WriteIkToolOutputs(const IkProblem& p, const IkToolResult& r, const IkToolOutputs& out,
                                                      const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  std::vector<std::filesystem::path> written;
  const std::size_t nf = r.states.size(), ns = p.data.num_sensors();
  written.push_back(dir / out.motion_file);
  io::WriteSto(written.back(), IkMotionTable(p.data.time_s, p.osim.coordinates, OsimCoordinateValues(p, r)));

  Eigen::MatrixXd sq(static_cast<Eigen::Index>(nf), static_cast<Eigen::Index>(ns)), loc(sq.rows(), 3 * sq.cols());
  KinematicsData kd(p.model);
  for (std::size_t f = 0; f < nf; ++f) {
    CalcForwardKinematics(p.model, r.states[f], kd);
    for (std::size_t s = 0; s < ns; ++s) {
      const Vec3 x = SensorPose(p.model, kd, static_cast<int>(s)).p;
      const Sample& m = p.data.at(f, s);
      const auto row = static_cast<Eigen::Index>(f), col = static_cast<Eigen::Index>(s);
      sq(row, col) = m.valid() ? (x - m.p_world).squaredNorm() : 0.0;
      loc.row(row).segment<3>(3 * col) = x.transpose();
    }
  }
  if (out.report_errors) {
    written.push_back(dir / IkMarkerErrorsFileName(out.tool_name));
    io::WriteSto(written.back(), IkMarkerErrorsTable(p.data.time_s, sq));
  }
  if (out.report_marker_locations) {
    written.push_back(dir / IkMarkerLocationsFileName(out.tool_name));
    io::WriteSto(written.back(), IkMarkerLocationsTable(p.data.time_s, p.data.sensor_names, loc));
  }
  return written;
}

IkToolRun RunIkTool(const std::filesystem::path& setup_file, const ToolOverrides& o, const std::filesystem::path& out_dir) {
  IkToolOutputs outputs;
  std::optional<IkSetup> setup;
  if (!setup_file.empty()) {
    RequireFile(setup_file, "setup file", nullptr, "");
    setup = ReadIkSetup(setup_file.string());
    if (!setup->name.empty()) outputs.tool_name = setup->name;
    if (!setup->output_motion_file.empty()) outputs.motion_file = setup->output_motion_file.filename();
    outputs.report_errors = setup->report_errors;
    outputs.report_marker_locations = setup->report_marker_locations;
  } else {
    if (o.model_file.empty() || o.data_file.empty()) throw InputError("without a setup, give both --model (.osim) and --data (.trc)");
    outputs.tool_name = o.data_file.stem().string();
    outputs.motion_file = outputs.tool_name + "_ik.mot";
  }
  IkToolRun run{setup ? BuildIkProblem(*setup, o) : BuildIkProblem(o.model_file, o.data_file, o.time_range_s), {}, {}};
  run.result = SolveIkProblem(run.problem);
  run.written = WriteIkToolOutputs(run.problem, run.result, outputs, out_dir);
  return run;
}

}  // namespace kinefit::opensim
