#include "kinefit/opensim/imu_tool.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <numeric>
#include <set>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/ik/lm_solver.h"
#include "kinefit/io/sto.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/kinematics/observability.h"
#include "kinefit/math/so3.h"
#include "kinefit/opensim/ik_outputs.h"
#include "kinefit/opensim/ik_tool.h"
#include "kinefit/opensim/xml.h"

namespace kinefit::opensim {
namespace {

// σ0 of the LM cost: any scale gives the same optimum; 1° keeps the solver's tests in
// their documented units.
constexpr double kSigma0Rad = std::numbers::pi / 180.0;
constexpr double kTimeSlackS = 1e-9;  // frame times are printed decimals
constexpr double kDegPerRad = 180.0 / std::numbers::pi;

// "femur_r_imu" → "femur_r"; "" when the name is not <body>_imu.
std::string BodyOfImu(const std::string& imu) {
  constexpr std::string_view kSuffix = "_imu";
  if (imu.size() <= kSuffix.size() || imu.compare(imu.size() - kSuffix.size(), kSuffix.size(), kSuffix) != 0) return "";
  return imu.substr(0, imu.size() - kSuffix.size());
}

Vec3 HeadingAxis(const std::string& axis) {
  const double sign = axis[0] == '-' ? -1.0 : 1.0;
  return sign * Vec3::Unit(axis.back() - 'x');
}

// The rotation about `up` that turns `heading`'s horizontal part onto `forward`'s.
double HeadingAngle(const Vec3& heading, const Vec3& forward, const Vec3& up, const std::string& where) {
  const Vec3 h = heading - up * up.dot(heading), f = forward - up * up.dot(forward);
  if (h.norm() < 1e-3 || f.norm() < 1e-3) {
    throw InputError(where + ": the base IMU's heading axis (or its body's X axis) is vertical in the calibration pose: "
                             "choose the axis of the base IMU that points forward in <base_heading_axis>");
  }
  return std::atan2(up.dot(h.cross(f)), h.dot(f));
}

void RequireFile(const std::filesystem::path& p, const std::string& what, const std::string& where) {
  if (std::filesystem::is_regular_file(p)) return;
  throw InputError(where + what + " '" + p.string() + "' does not exist: check the path (relative paths in a setup are "
                   "taken from the setup file's folder, on the command line from the current folder)");
}

std::string FieldWhere(const IkToolSetup& s, const std::string& field) {
  const auto line = s.lines.find(field);
  return s.file + ":" + (line != s.lines.end() ? std::to_string(line->second) : "?") + ": <" + field + ">: ";
}

// The segments with an IMU and their ancestors: what the IMUs' orientations depend on.
std::set<std::string> SegmentsAboveImus(const ModelSpec& spec) {
  std::map<std::string, std::string> parent_of;
  for (const JointSpec& j : spec.joints) parent_of[j.child] = j.parent;
  std::set<std::string> above;
  for (const SensorSpec& s : spec.sensors) {
    for (std::string seg = s.segment; above.insert(seg).second;) {
      const auto it = parent_of.find(seg);
      if (it == parent_of.end()) break;
      seg = it->second;
    }
  }
  return above;
}

// Locks every coordinate the IMUs cannot observe: translations (orientations carry no
// position) and the coordinates of joints with no IMU at or below their child. Returns
// their names. Coupled coordinates follow their coupler and stay free.
std::vector<std::string> HoldUnobserved(ModelSpec& spec, const OsimModel& om) {
  const std::set<std::string> observed = SegmentsAboveImus(spec);
  std::set<std::string> dependent;
  for (const CouplerSpec& c : spec.couplers) dependent.insert(c.dependent);
  std::vector<std::string> held;
  for (JointSpec& j : spec.joints) {
    for (CoordinateSpec& c : j.coordinates) {
      if (c.locked || dependent.count(c.name) > 0) continue;
      const OsimCoordinate* oc = om.FindCoordinate(c.name);
      const bool translational = oc != nullptr ? oc->motion == MotionType::kTranslational : c.unit == "m";
      if (translational || observed.count(j.child) == 0) {
        c.locked = true;
        held.push_back(c.name);
      }
    }
  }
  return held;
}

// The solver's model: `full` without the segments below which no IMU sits (arms, toes,
// patellae of a lower-body IMU set). They cannot change the objective; leaving them out
// halves the forward kinematics. Couplers and locks of dropped joints go with them; when
// a kept joint's function or coupler reads a dropped coordinate, nothing is dropped.
Model SolverModel(const Model& full) {
  ModelSpec spec = ToSpec(full);
  const std::set<std::string> keep = SegmentsAboveImus(spec);
  std::set<std::string> kept_coordinates, dropped_coordinates;
  for (const JointSpec& j : spec.joints) {
    for (const CoordinateSpec& c : j.coordinates) (keep.count(j.child) > 0 ? kept_coordinates : dropped_coordinates).insert(c.name);
  }
  const auto reads_dropped = [&](const std::vector<std::string>& names) {
    return std::any_of(names.begin(), names.end(), [&](const std::string& n) { return dropped_coordinates.count(n) > 0; });
  };
  for (const JointSpec& j : spec.joints) {
    if (keep.count(j.child) == 0) continue;
    for (const TransformAxisSpec& a : j.transform) {
      if (reads_dropped(a.coordinates)) return full;
    }
  }
  for (const CouplerSpec& c : spec.couplers) {
    if (kept_coordinates.count(c.dependent) > 0 && reads_dropped(c.independent)) return full;
  }
  // Lengths serve scaling and reports, never the solver; dropping children must not make
  // one undefined.
  for (std::size_t i = 0; i < spec.segments.size(); ++i) {
    const double length = full.segments()[i].length_m;
    spec.segments[i].length_m = length > 0.0 ? length : 1.0;
  }
  std::erase_if(spec.segments, [&](const SegmentSpec& x) { return keep.count(x.name) == 0; });
  std::erase_if(spec.joints, [&](const JointSpec& x) { return keep.count(x.child) == 0; });
  std::erase_if(spec.couplers, [&](const CouplerSpec& x) { return dropped_coordinates.count(x.dependent) > 0; });
  std::erase_if(spec.locks, [&](const LockSpec& x) {
    return dropped_coordinates.count(x.coordinate) > 0 ||
           (x.coordinate.empty() && std::none_of(spec.joints.begin(), spec.joints.end(), [&](const JointSpec& j) { return j.name == x.joint; }));
  });
  return BuildModel(spec);
}

}  // namespace

State ImuIkStart(const ImuIkProblem& p, LmSolver& solver) {
  const std::size_t ns = p.data.num_sensors();
  const FrameTargets targets{p.data.time_s[0], std::span(p.data.samples).first(ns)};
  std::vector<Pose> X(p.solver_model.segments().size());
  const State reference = State::Reference(p.solver_model);
  const Pose root = RootPose(p.solver_model, reference);
  State best = reference;
  double best_cost = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 4; ++k) {
    State s = reference;
    Pose turned = root;
    turned.R = Eigen::AngleAxisd(k * std::numbers::pi / 2.0, p.osim.up).toRotationMatrix() * root.R;
    SetRootPose(p.solver_model, turned, s);
    solver.Reset(s);
    const FrameReport rep = solver.Solve(targets, s, X);
    if (rep.cost < best_cost) {
      best_cost = rep.cost;
      best = s;
    }
  }
  solver.Reset(best);
  return best;
}

void ToFullState(const ImuIkProblem& p, const State& solved, State& full) {
  for (std::size_t i = 0; i < p.full_q_index.size(); ++i) full.q[p.full_q_index[i]] = solved.q[static_cast<Eigen::Index>(i)];
  for (std::size_t j = 0; j < p.full_joint.size(); ++j) full.R_jointP_jointC[static_cast<std::size_t>(p.full_joint[j])] = solved.R_jointP_jointC[j];
  full.R_root = solved.R_root;
  EnforceCouplers(p.model, full);
}

Mat3 SensorToOpenSimRotation(const Vec3& xyz_rad) {
  return AxisRotation(2, xyz_rad.z()) * AxisRotation(1, xyz_rad.y()) * AxisRotation(0, xyz_rad.x());
}

std::string SetupToolName(const std::filesystem::path& setup) {
  RequireFile(setup, "setup file", "");
  const internal::XmlFile xml(ReadFile(setup), setup.string());
  return xml.object().name();
}

ImuPlacerResult PlaceImus(const ImuPlacerSetup& setup, const OsimModel& om, const std::string& osim_text,
                          const io::OrientationTable& cal) {
  const std::string& base = setup.base_imu_label;
  if (base.empty() != setup.base_heading_axis.empty()) {
    throw InputError(setup.file + ": <base_imu_label> and <base_heading_axis> go together: give both for the heading "
                                  "correction, or leave both empty for none");
  }
  if (cal.time_s.empty()) throw InputError("the calibration orientations hold no frame: the placer needs the first frame");
  const Model model = BuildModel(om.spec);
  KinematicsData kd(model);
  CalcForwardKinematics(model, State::Reference(model), kd);
  const Mat3 R_ground_imuworld = SensorToOpenSimRotation(setup.sensor_to_opensim_rotations);
  std::vector<Mat3> R_ground_imu(cal.labels.size());
  for (std::size_t k = 0; k < cal.labels.size(); ++k) R_ground_imu[k] = R_ground_imuworld * cal.at(0, k).toRotationMatrix();

  ImuPlacerResult r;
  if (!base.empty()) {
    const int col = cal.Column(base);
    if (col < 0) throw InputError(setup.file + ": <base_imu_label> '" + base + "': the calibration file has no such column");
    const int seg = model.FindSegment(BodyOfImu(base));
    if (seg < 0) throw InputError(setup.file + ": <base_imu_label> '" + base + "': the model has no body '" + BodyOfImu(base) + "'");
    const Vec3 heading = R_ground_imu[static_cast<std::size_t>(col)] * HeadingAxis(setup.base_heading_axis);
    r.heading_correction_rad = HeadingAngle(heading, kd.X_world_segment[static_cast<std::size_t>(seg)].R.col(0), om.up, setup.file);
    const Mat3 R_turn = Eigen::AngleAxisd(r.heading_correction_rad, om.up).toRotationMatrix();
    for (Mat3& R : R_ground_imu) R = R_turn * R;
  }
  for (std::size_t k = 0; k < cal.labels.size(); ++k) {
    const std::string& imu = cal.labels[k];
    const int seg = model.FindSegment(BodyOfImu(imu));
    if (seg < 0) {
      r.warnings.push_back("calibration column '" + imu + "' names no body of the model (<body>_imu): not placed");
      continue;
    }
    r.placements.push_back({imu, kd.X_world_segment[static_cast<std::size_t>(seg)].R.transpose() * R_ground_imu[k]});
  }
  if (r.placements.empty()) {
    throw InputError("no calibration column names a body of model '" + om.file + "' (columns are <body>_imu, e.g. pelvis_imu)");
  }
  r.placed_osim = PlaceImuFrames(osim_text, om.file, r.placements);
  return r;
}

ImuPlacerResult RunImuPlacer(const std::filesystem::path& setup_file, const ToolOverrides& o,
                             std::filesystem::path* output_model) {
  RequireFile(setup_file, "setup file", "");
  const ImuPlacerSetup s = ReadImuPlacerSetup(setup_file.string());
  const auto model_file = o.model_file.empty() ? s.model_file : o.model_file;
  const auto cal_file = o.data_file.empty() ? s.orientation_file_for_calibration : o.data_file;
  if (model_file.empty()) throw InputError(s.file + ": the setup has no <model_file>: give one, or --model (an .osim)");
  if (cal_file.empty()) throw InputError(s.file + ": the setup has no <orientation_file_for_calibration>: give one, or --data");
  RequireFile(model_file, "model file", o.model_file.empty() ? s.file + ": <model_file>: " : "");
  RequireFile(cal_file, "calibration orientations", o.data_file.empty() ? s.file + ": <orientation_file_for_calibration>: " : "");
  const std::string text = ReadFile(model_file);
  ImuPlacerResult r = PlaceImus(s, ParseOsim(text, model_file.string()), text, io::ReadOpenSenseQuaternions(cal_file));
  if (output_model != nullptr) {
    *output_model = s.output_model_file.empty() ? std::filesystem::path("calibrated_" + model_file.filename().string())
                                                : s.output_model_file.filename();
  }
  return r;
}

ImuIkProblem BuildImuIkProblem(OsimModel om, const io::OrientationTable& table, const Mat3& R_ground_imuworld,
                               const std::vector<OrientationWeight>& weights, double t0, double t1, const std::string& file) {
  ImuIkProblem p;
  p.warnings = om.warnings;
  ModelSpec spec = om.spec;
  spec.sensors.clear();
  std::vector<std::size_t> columns;
  for (std::size_t k = 0; k < table.labels.size(); ++k) {
    const std::string& imu = table.labels[k];
    const auto w = std::find_if(weights.begin(), weights.end(), [&](const OrientationWeight& x) { return x.name == imu; });
    const double weight = w != weights.end() ? w->weight : 1.0;
    if (!(weight > 0.0)) continue;
    const OsimFrame* frame = om.FindFrame(imu);
    if (frame == nullptr || frame->body == "ground") {
      p.warnings.push_back("orientation column '" + imu + "' is no IMU frame of the model: ignored");
      continue;
    }
    spec.sensors.push_back({imu, "orientation", frame->body, frame->X_body_frame, {}});
    columns.push_back(k);
    p.imu_weight.push_back(weight);
  }
  for (const OrientationWeight& w : weights) {
    if (table.Column(w.name) < 0) p.warnings.push_back("orientation weight '" + w.name + "' (line " + std::to_string(w.line) + ") names no column of the data: ignored");
  }
  if (spec.sensors.empty()) {
    throw InputError::InFile(file, "no column is an IMU frame of model '" + om.file +
                                       "': the model must carry the <body>_imu frames (kinefit imu-place writes them)");
  }
  p.held = HoldUnobserved(spec, om);
  p.model = BuildModel(spec);
  p.solver_model = SolverModel(p.model);
  p.full_q_index.assign(static_cast<std::size_t>(p.solver_model.num_q()), -1);
  for (const Coordinate& c : p.solver_model.coordinates()) {
    if (c.q_index >= 0) p.full_q_index[static_cast<std::size_t>(c.q_index)] = p.model.coordinates()[static_cast<std::size_t>(p.model.FindCoordinate(c.name))].q_index;
  }
  for (const Joint& j : p.solver_model.joints()) p.full_joint.push_back(p.model.FindJoint(j.name));
  for (const UnobservedDof& u : CheckObservability(p.model).unobserved) p.warnings.push_back(u.message);
  p.osim = std::move(om);

  Measurements& d = p.data;
  for (const SensorSpec& s : spec.sensors) {
    d.sensor_names.push_back(s.name);
    d.kinds.push_back(SensorKind::kOrientation);
  }
  for (std::size_t f = 0; f < table.time_s.size(); ++f) {
    const double t = table.time_s[f];
    if (t < t0 - kTimeSlackS || t > t1 + kTimeSlackS) continue;
    d.time_s.push_back(t);
    for (std::size_t c : columns) {
      Sample s;
      s.R_world = R_ground_imuworld * table.at(f, c).toRotationMatrix();
      d.samples.push_back(s);
    }
  }
  if (d.time_s.empty()) {
    throw InputError::InFile(file, "no frame lies in the time range [" + std::to_string(t0) + ", " + std::to_string(t1) +
                                       "] s: give a range within the data's times");
  }
  return p;
}

void OrientationErrors(const ImuIkProblem& p, std::size_t frame, const State& state, KinematicsData& kd,
                       Eigen::Ref<Eigen::VectorXd> errors) {
  CalcForwardKinematics(p.model, state, kd);
  for (std::size_t s = 0; s < p.data.num_sensors(); ++s) {
    const Mat3& R_meas = p.data.at(frame, s).R_world;
    errors[static_cast<Eigen::Index>(s)] = LogSO3(R_meas.transpose() * SensorPose(p.model, kd, static_cast<int>(s)).R).norm();
  }
}

LmOptions ImuIkSolverOptions(const ImuIkProblem& p, double step_tolerance) {
  LmOptions o;
  for (double w : p.imu_weight) o.orientation_sigma_rad.push_back(kSigma0Rad / std::sqrt(w));
  o.default_orientation_sigma_rad = kSigma0Rad;
  o.step_tolerance = step_tolerance;
  o.cost_tolerance = 0.0;
  o.predicted_tolerance = 0.0;
  o.max_iterations = 100;
  o.prior_sigma = 1e12;  // OpenSim has no prior
  return o;
}

ImuIkResult SolveImuIk(const ImuIkProblem& p, double step_tolerance) {
  LmSolver solver(p.solver_model, ImuIkSolverOptions(p, step_tolerance));
  const std::size_t nf = p.data.num_frames(), ns = p.data.num_sensors();
  std::vector<Pose> X(p.solver_model.segments().size());
  KinematicsData kd(p.model);
  State state = ImuIkStart(p, solver);
  ImuIkResult r{std::vector<State>(nf, State::Reference(p.model)),
                Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(nf), static_cast<Eigen::Index>(ns)), std::vector<double>(nf), 0};
  Eigen::VectorXd errors(static_cast<Eigen::Index>(ns));  // no allocation below
  for (std::size_t f = 0; f < nf; ++f) {
    const auto t_start = std::chrono::steady_clock::now();
    const FrameReport rep = solver.Solve({p.data.time_s[f], std::span(p.data.samples).subspan(f * ns, ns)}, state, X);
    r.solve_us[f] = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t_start).count();
    if (rep.termination != Termination::kConverged) ++r.not_converged;
    ToFullState(p, state, r.states[f]);
    OrientationErrors(p, f, r.states[f], kd, errors);
    r.orientation_error_rad.row(static_cast<Eigen::Index>(f)) = errors.transpose();
  }
  return r;
}

std::vector<std::filesystem::path> WriteImuIkOutputs(const ImuIkProblem& p, const ImuIkResult& r, const ImuIkOutputs& out,
                                                     const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  std::vector<std::filesystem::path> written;
  written.push_back(dir / out.motion_file);
  io::WriteSto(written.back(), IkMotionTable(p.data.time_s, p.osim.coordinates, OsimCoordinateValues(p.osim, p.model, r.states)));
  if (out.report_errors) {
    written.push_back(dir / ImuOrientationErrorsFileName(out.tool_name));
    io::WriteSto(written.back(), ImuOrientationErrorsTable(p.data.time_s, p.data.sensor_names, r.orientation_error_rad));
  }
  const std::size_t nf = r.states.size();
  const auto mean = [nf](const std::vector<double>& v) { return nf > 0 ? std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(nf) : 0.0; };
  nlohmann::json j;
  j["model"] = p.osim.file;
  j["frames"] = nf;
  j["imus"] = p.data.sensor_names;
  j["held_coordinates"] = p.held;  // not observed by orientations: held at their defaults
  j["orientation_error_mean_deg"] = r.orientation_error_rad.size() > 0 ? r.orientation_error_rad.mean() * kDegPerRad : 0.0;
  j["orientation_error_max_deg"] = r.orientation_error_rad.size() > 0 ? r.orientation_error_rad.maxCoeff() * kDegPerRad : 0.0;
  j["solve_us_mean"] = mean(r.solve_us);
  j["frames_not_converged"] = r.not_converged;
  j["warnings"] = p.warnings;
  written.push_back(dir / "summary.json");
  WriteFileAtomic(written.back(), j.dump(2) + "\n");
  return written;
}

ImuIkRun RunImuIkTool(const std::filesystem::path& setup_file, const ToolOverrides& o, const std::filesystem::path& out_dir) {
  RequireFile(setup_file, "setup file", "");
  const ImuIkSetup s = ReadImuIkSetup(setup_file.string());
  const auto model_file = o.model_file.empty() ? s.model_file : o.model_file;
  const auto data_file = o.data_file.empty() ? s.orientations_file : o.data_file;
  if (model_file.empty()) {
    throw InputError(s.file + ": the setup has no <model_file>: give one, or --model (the model kinefit imu-place wrote)");
  }
  if (data_file.empty()) throw InputError(s.file + ": the setup has no <orientations_file>: give one, or --data");
  RequireFile(model_file, "model file", o.model_file.empty() ? FieldWhere(s, "model_file") : "");
  RequireFile(data_file, "orientations file", o.data_file.empty() ? FieldWhere(s, "orientations_file") : "");
  const auto range = o.time_range_s.value_or(std::array<double, 2>{s.t_begin_s, s.t_end_s});
  ImuIkOutputs outputs;
  if (!s.name.empty()) outputs.tool_name = s.name;
  outputs.motion_file = s.output_motion_file.empty() ? std::filesystem::path(data_file.stem().string() + "_ik.mot")
                                                     : s.output_motion_file.filename();
  outputs.report_errors = s.report_errors;
  // Built before the aggregate: no throw inside its brace-initialiser (GCC PR66139).
  ImuIkRun run;
  run.problem = BuildImuIkProblem(ReadOsim(model_file.string()), io::ReadOpenSenseQuaternions(data_file),
                                  SensorToOpenSimRotation(s.sensor_to_opensim_rotations), s.orientation_weights, range[0],
                                  range[1], data_file.string());
  if (auto note = ConstraintWeightNote(s, run.problem.model.couplers().size())) run.problem.warnings.push_back(std::move(*note));
  run.result = SolveImuIk(run.problem);
  run.written = WriteImuIkOutputs(run.problem, run.result, outputs, out_dir);
  return run;
}

}  // namespace kinefit::opensim
