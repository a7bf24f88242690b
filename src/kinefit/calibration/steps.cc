// The steps of Calibrate (steps.h).
#include "kinefit/calibration/steps.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "kinefit/common/error.h"
#include "kinefit/common/text.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/math/rigid_fit.h"
#include "kinefit/math/so3.h"
#include "kinefit/math/units.h"
#include "kinefit/model/model_spec.h"

namespace kinefit::calib {

namespace {

// A cluster template whose markers are within this of one line cannot fix a rotation.
constexpr double kClusterMinSpread_m = 0.005;

// Upright frame: 3-axis `up`, 1-axis `lateral` orthogonalised against it, 2 = 3 × 1.
std::optional<Mat3> UprightFrame(const Vec3& lateral, const Vec3& up) {
  Vec3 e1 = lateral - lateral.dot(up) * up;
  if (e1.norm() < 1e-9) return std::nullopt;
  e1.normalize();
  Mat3 R;
  R.col(0) = e1;
  R.col(1) = up.cross(e1);
  R.col(2) = up;
  return R;
}

// Segment frame from its 3-axis and the direction its 1-axis is orthogonalised from
// (method.md §2); `fallback` when the two are parallel.
Mat3 FrameFromAxes(const Vec3& e3, const Vec3& lateral, const Mat3& fallback) {
  return UprightFrame(lateral, e3).value_or(fallback);
}

[[noreturn]] void UnknownName(const std::string& what, const std::string& name, const std::vector<std::string>& names,
                              const std::string& plural) {
  const auto close = CloseMatches(name, names);
  throw InputError(what + " '" + name + "'" +
                   (close.empty() ? "; " + plural + ": " + Join(names) : "; did you mean " + Join(close, " or ") + "?"));
}

// Why a segment has no position source, and what it would need (6.3, 5.3).
std::string WhyNoPosition(const Model& model, int g, const PoseSource& src, const std::vector<Sample>& ref) {
  const std::string& seg = model.segments()[g].name;
  std::vector<std::string> markers, orient;
  for (int s : model.SensorsOn(g)) {
    if (!ref[s].valid()) continue;
    if (model.sensors()[s].kind == SensorKind::kPosition) markers.push_back(model.sensors()[s].name);
    if (model.sensors()[s].kind == SensorKind::kOrientation) orient.push_back(model.sensors()[s].name);
  }
  const std::string need =
      "a centre needs the segment's position and orientation: a combined sensor, >= 3 markers not on one line, "
      "or a marker beside an orientation sensor";
  if (src.kind == SourceKind::kOrientation) {
    return seg + " has only orientation sensors (" + Join(orient) + "), which cannot locate a centre (thesis 6.3); " + need;
  }
  if (markers.empty()) return seg + " has no sensor seen in the reference posture; " + need;
  return seg + " has " + std::to_string(markers.size()) + " usable marker(s) (" + Join(markers) + "); " + need;
}

}  // namespace

std::string Mm(double m) { return fmt::format("{:.1f} mm", m * 1e3); }
std::string RomText(const Vec3& rom_deg) {
  return fmt::format("{:.1f}°, {:.1f}°, {:.1f}° about axes 1, 2, 3", rom_deg.x(), rom_deg.y(), rom_deg.z());
}

void CropToTimeRange(const CalibrationOptions::TimeRange& range, ExerciseSamples* ex) {
  std::vector<double> time_s;
  std::vector<Sample> samples;
  for (std::size_t f = 0; f < ex->num_frames(); ++f) {
    if (ex->time_s[f] < range.begin_s - 1e-9 || ex->time_s[f] > range.end_s + 1e-9) continue;
    time_s.push_back(ex->time_s[f]);
    const auto fr = ex->frame(f);
    samples.insert(samples.end(), fr.begin(), fr.end());
  }
  if (time_s.empty()) {
    throw InputError(fmt::format("{}: the time range {:.3f}–{:.3f} s holds no frame (the exercise spans {:.3f}–{:.3f} s)", ex->name,
                                 range.begin_s, range.end_s, ex->time_s.empty() ? 0.0 : ex->time_s.front(),
                                 ex->time_s.empty() ? 0.0 : ex->time_s.back()));
  }
  ex->time_s = std::move(time_s);
  ex->samples = std::move(samples);
}

std::vector<ExerciseSamples> MapExercises(const Model& generic, const std::vector<Measurements>& exercises,
                                          const CalibrationOptions& o, CalibrationResult* res) {
  const std::size_t ns = generic.sensors().size();
  std::vector<ExerciseSamples> ex;
  std::vector<char> seen(ns, 0);
  int total_matched = 0;
  for (std::size_t e = 0; e < exercises.size(); ++e) {
    ExerciseSummary sum;
    sum.name = e < o.exercise_names.size() && !o.exercise_names[e].empty() ? o.exercise_names[e] : "exercise " + std::to_string(e + 1);
    sum.frames = exercises[e].num_frames();
    sum.duration_s = exercises[e].duration_s();
    sum.rate_hz = exercises[e].rate_hz();
    ex.push_back(MapToModel(generic, exercises[e], sum.name, &sum.unknown_sensors, &sum.sensors_matched));
    if (e < o.exercise_time_ranges.size() && o.exercise_time_ranges[e]) {
      CropToTimeRange(*o.exercise_time_ranges[e], &ex.back());
      sum.frames = ex.back().num_frames();
      sum.duration_s = ex.back().time_s.back() - ex.back().time_s.front();
    }
    total_matched += sum.sensors_matched;
    if (!sum.unknown_sensors.empty()) {
      res->warnings.push_back(sum.name + ": " + std::to_string(sum.unknown_sensors.size()) + " data column(s) are not sensors of model '" +
                              generic.name() + "' and were ignored: " + Join(sum.unknown_sensors));
    }
    if (sum.sensors_matched == 0) res->warnings.push_back(sum.name + ": none of its sensors belongs to the model; it was ignored");
    for (std::size_t f = 0; f < ex.back().num_frames(); ++f) {
      for (std::size_t s = 0; s < ns; ++s) seen[s] = seen[s] || ex.back().frame(f)[s].valid();
    }
    res->exercises.push_back(std::move(sum));
  }
  if (total_matched == 0) {
    std::vector<std::string> names;
    for (const Sensor& s : generic.sensors()) names.push_back(s.name);
    throw InputError("none of the exercises holds a sensor of model '" + generic.name() + "' (model sensors: " + Join(names) +
                     "; data sensors: " + Join(exercises.front().sensor_names) + ")");
  }
  for (std::size_t s = 0; s < ns; ++s) {
    if (!seen[s]) {
      res->warnings.push_back("sensor " + generic.sensors()[s].name +
                              " is in the model but has no valid sample in any exercise; its generic placement is kept");
    }
  }
  return ex;
}

ReferencePosture AverageReferencePosture(const Model& generic, const ExerciseSamples& rex, const CalibrationOptions& o,
                                         CalibrationResult* res) {
  const std::size_t ns = generic.sensors().size();
  if (rex.num_frames() == 0) throw InputError(rex.name + ": the reference exercise has no frames");
  const double t0 = o.reference_begin_s.value_or(rex.time_s.front());
  const double t1 = t0 + o.reference_duration_s;
  ReferencePosture rp;
  for (std::size_t f = 0; f < rex.num_frames(); ++f) {
    if (rex.time_s[f] >= t0 - 1e-9 && rex.time_s[f] <= t1 + 1e-9) rp.frames.push_back(f);
  }
  if (rp.frames.empty()) {
    throw InputError(fmt::format("{}: the reference interval {:.3f}–{:.3f} s holds no frame (the exercise spans {:.3f}–{:.3f} s)",
                                 rex.name, t0, t1, rex.time_s.front(), rex.time_s.back()));
  }
  res->reference = fmt::format("{}, {:.3f}–{:.3f} s ({} frames)", rex.name, rex.time_s[rp.frames.front()],
                               rex.time_s[rp.frames.back()], rp.frames.size());
  if (rp.frames.size() < 3) {
    res->warnings.push_back("the reference interval holds only " + std::to_string(rp.frames.size()) +
                            " frame(s); hold the reference posture for >= 0.5 s");
  }
  rp.samples.resize(ns);
  rp.count.assign(ns, 0);
  std::vector<std::string> moved;
  for (std::size_t s = 0; s < ns; ++s) {
    std::vector<Pose> poses;
    for (std::size_t f : rp.frames) {
      const Sample& x = rex.frame(f)[s];
      if (x.valid()) poses.push_back({x.R_world, x.p_world});
    }
    rp.count[s] = static_cast<int>(poses.size());
    if (poses.empty()) {
      rp.samples[s].quality = 0.0;
      continue;
    }
    const Pose mean = AveragePoses(poses);
    rp.samples[s].quality = 1.0;
    rp.samples[s].p_world = mean.p;
    rp.samples[s].R_world = mean.R;
    double dp = 0.0, da = 0.0;
    for (const Pose& X : poses) {
      dp = std::max(dp, (X.p - mean.p).norm());
      da = std::max(da, LogSO3(mean.R.transpose() * X.R).norm());
    }
    const SensorKind kind = generic.sensors()[s].kind;
    if ((MeasuresPosition(kind) && dp > o.still_position_m) || (MeasuresOrientation(kind) && da > o.still_angle_deg * kRadPerDeg)) {
      moved.push_back(fmt::format("{} ({}, {:.1f}°)", generic.sensors()[s].name, Mm(MeasuresPosition(kind) ? dp : 0.0), da * kDegPerRad));
    }
  }
  if (!moved.empty()) {
    rp.still = false;
    res->warnings.push_back("the subject was not still during the reference interval (" + res->reference + "): " + Join(moved) +
                            "; segment frames and sensor placements assume the reference posture there — choose a still interval");
  }
  return rp;
}

std::vector<PoseSource> ChoosePoseSources(const Model& generic, const std::vector<Sample>& ref, std::vector<std::string>* warnings) {
  const std::size_t nseg = generic.segments().size();
  std::vector<PoseSource> src(nseg);
  for (std::size_t g = 0; g < nseg; ++g) {
    PoseSource& ps = src[g];
    std::vector<int> markers;
    int orient = -1;
    for (int s : generic.SensorsOn(static_cast<int>(g))) {
      if (!ref[s].valid()) continue;
      const SensorKind kind = generic.sensors()[s].kind;
      if (kind == SensorKind::kCombined && ps.kind == SourceKind::kNone) {
        ps.kind = SourceKind::kSensor;
        ps.sensor = s;
      }
      if (kind == SensorKind::kPosition) markers.push_back(s);
      if (kind == SensorKind::kOrientation && orient < 0) orient = s;
    }
    if (ps.kind == SourceKind::kSensor) continue;
    if (markers.size() >= 3) {
      Vec3 centroid = Vec3::Zero();
      for (int s : markers) centroid += ref[s].p_world;
      centroid /= static_cast<double>(markers.size());
      std::vector<Vec3> p;
      for (int s : markers) p.push_back(ref[s].p_world - centroid);
      try {
        (void)FitRigid(p, p, {}, kClusterMinSpread_m);
        ps.kind = SourceKind::kCluster;
        ps.markers = markers;
        ps.p_cluster = p;  // the virtual sensor: world axes and the centroid in the reference posture
        continue;
      } catch (const InputError&) {
        warnings->push_back(generic.segments()[g].name + ": its markers lie within 5 mm of one line; they cannot form a virtual combined sensor");
      }
    }
    if (orient >= 0) {
      ps.sensor = orient;
      if (!markers.empty()) {
        ps.kind = SourceKind::kOrientationPlusPosition;
        ps.position_sensor = markers.front();
      } else {
        ps.kind = SourceKind::kOrientation;
      }
    }
  }
  return src;
}

SourcePoses CalcAllSourcePoses(const std::vector<PoseSource>& src, const std::vector<ExerciseSamples>& ex,
                               const ReferencePosture& reference, int reference_exercise) {
  const std::size_t nseg = src.size();
  SourcePoses sp;
  sp.num_segments = nseg;
  sp.X.resize(ex.size());
  sp.q.resize(ex.size());
  for (std::size_t e = 0; e < ex.size(); ++e) {
    sp.X[e].assign(ex[e].num_frames() * nseg, Pose::Identity());
    sp.q[e].assign(ex[e].num_frames() * nseg, 0.0);
    for (std::size_t f = 0; f < ex[e].num_frames(); ++f) {
      for (std::size_t g = 0; g < nseg; ++g) sp.q[e][f * nseg + g] = CalcSourcePose(src[g], ex[e].frame(f), &sp.X[e][f * nseg + g]);
    }
  }
  sp.X_reference.resize(nseg);
  const auto re = static_cast<std::size_t>(reference_exercise);
  for (std::size_t g = 0; g < nseg; ++g) {
    std::vector<Pose> poses;
    for (std::size_t f : reference.frames) {
      if (sp.quality(re, f, static_cast<int>(g)) > 0.0) poses.push_back(sp.pose(re, f, static_cast<int>(g)));
    }
    if (!poses.empty()) sp.X_reference[g] = AveragePoses(poses);
  }
  return sp;
}

Heading HeadingFrame(const Model& generic, const std::vector<Sample>& ref, const CalibrationOptions& o, std::vector<std::string>* warnings) {
  const Vec3 up = o.up_world.normalized();
  KinematicsData generic_ref(generic);
  CalcForwardKinematics(generic, State::Reference(generic), generic_ref);
  int base = generic.root();
  if (!o.base_segment.empty()) {
    base = generic.FindSegment(o.base_segment);
    if (base < 0) {
      std::vector<std::string> names;
      for (const Segment& s : generic.segments()) names.push_back(s.name);
      UnknownName("CalibrationOptions.base_segment: unknown segment", o.base_segment, names, "segments");
    }
  }
  Mat3 R_lat0 = UprightFrame(Vec3::UnitX(), up).value_or(Mat3::Identity());
  std::optional<Mat3> R_world_base;
  std::vector<Vec3> local, world;
  for (int s : generic.SensorsOn(base)) {
    const Sensor& sensor = generic.sensors()[s];
    if (!ref[s].valid()) continue;
    if (MeasuresOrientation(sensor.kind) && !R_world_base) R_world_base = ref[s].R_world * sensor.X_segment_sensor.R.transpose();
    if (sensor.kind == SensorKind::kPosition) {
      local.push_back(sensor.X_segment_sensor.p);
      world.push_back(ref[s].p_world);
    }
  }
  if (!R_world_base && local.size() >= 3) {
    try {
      R_world_base = FitRigid(local, world, {}, kClusterMinSpread_m).X_world_local.R;
    } catch (const InputError&) {
    }
  }
  if (R_world_base) {
    const Mat3 R_world_root = *R_world_base * generic_ref.X_world_segment[base].R.transpose();
    auto R = UprightFrame(R_world_root.col(0), up);
    if (!R) R = UprightFrame(R_world_root.col(1).cross(up), up);
    if (R) return {*R, true};
  } else {
    warnings->push_back("the heading cannot be taken from segment " + generic.segments()[base].name +
                        " (no orientation sensor and fewer than 3 markers in the reference posture); the world 1-axis is taken as lateral");
  }
  return {R_lat0, false};
}

std::vector<std::optional<GivenCentre>> GivenCentres(const Model& generic, const CalibrationOptions& o,
                                                     const ReferencePosture& reference, const std::string& reference_text) {
  std::vector<std::optional<GivenCentre>> given(generic.joints().size());
  std::vector<std::string> joint_names;
  for (const Joint& jt : generic.joints()) joint_names.push_back(jt.name);
  for (const LandmarkCentre& lc : o.landmark_centres) {
    const int j = generic.FindJoint(lc.joint);
    if (j < 0) UnknownName("landmark centre: unknown joint", lc.joint, joint_names, "joints");
    if (lc.sensors.empty()) throw InputError("landmark centre of " + lc.joint + ": no landmark sensors given");
    Vec3 sum = Vec3::Zero();
    for (const std::string& name : lc.sensors) {
      const int s = generic.FindSensor(name);
      if (s < 0 || generic.sensors()[s].kind != SensorKind::kPosition) {
        throw InputError("landmark centre of " + lc.joint + ": '" + name + "' is not a position sensor (marker) of model '" + generic.name() + "'");
      }
      if (!reference.samples[s].valid()) {
        throw InputError("landmark centre of " + lc.joint + ": marker " + name + " has no valid sample in the reference posture (" +
                         reference_text + ")");
      }
      sum += reference.samples[s].p_world;
    }
    given[j] = GivenCentre{sum / static_cast<double>(lc.sensors.size()), "landmarks " + Join(lc.sensors), false};
  }
  for (const RegressionCentre& rc : o.regression_centres) {
    const GivenCentre g = HipCentreByRegression(generic, rc, reference, reference_text);
    const int j = generic.FindJoint(rc.joint);
    if (given[j]) throw InputError(rc.joint + ": both a landmark and a regression centre were given; choose one");
    given[j] = g;
  }
  return given;
}

std::vector<Vec3> RangeOfMotion(const Model& model, const std::vector<std::optional<Mat3>>& R_seg_source, const SourcePoses& poses) {
  std::vector<Vec3> rom(model.joints().size(), Vec3::Zero());
  for (std::size_t j = 0; j < model.joints().size(); ++j) {
    const Joint& joint = model.joints()[j];
    if (!R_seg_source[joint.parent] || !R_seg_source[joint.child]) continue;
    Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
    for (std::size_t e = 0; e < poses.X.size(); ++e) {
      for (std::size_t f = 0; f < poses.frames(e); ++f) {
        if (poses.quality(e, f, joint.parent) <= 0.0 || poses.quality(e, f, joint.child) <= 0.0) continue;
        const Mat3 R_world_P = poses.pose(e, f, joint.parent).R * R_seg_source[joint.parent]->transpose();
        const Mat3 R_world_C = poses.pose(e, f, joint.child).R * R_seg_source[joint.child]->transpose();
        const Mat3 R_joint = (R_world_P * joint.X_parent_jointP.R).transpose() * R_world_C * joint.X_child_jointC.R;
        const Vec3 a = Bryant123FromMatrix(R_joint);
        lo = lo.cwiseMin(a);
        hi = hi.cwiseMax(a);
      }
    }
    if (lo.allFinite()) rom[j] = (hi - lo) * kDegPerRad;
  }
  return rom;
}

namespace {

// The frame-selection thresholds raised above the noise, so that frames differing only by
// noise never count as information: above the largest change between any two frames of
// the still reference interval (×1.2; pairs rather than an RMS, because such noise is far
// from isotropic). When the clusters' own noise (SourceNoise) would still pass them —
// 3 mm on a 3-marker plate turns it by more than 2° between frames, and the reference
// interval misses it when such noise fails its "still" test — the frames are compared
// after a moving average of the relative rotation over 2 kSmoothHalfWidth + 1 frames,
// whose noise is that many times smaller in variance, against kSelectionNoiseMultiple ×
// its predicted RMS change. (Comparing the raw rotations against a raised threshold would
// keep the frames whose noise happens to be large, and bias the fit by more than
// PredictedCentreBias says.)
constexpr double kSelectionNoiseMultiple = 1.5;
constexpr std::size_t kSmoothHalfWidth = 5;

struct SelectionThresholds {
  double rotation_rad = 0.0, distance_m = 0.0;
  bool smooth = false;  // compare moving averages of the relative rotation
};
SelectionThresholds NoiseRaisedThresholds(int K, int L, const SourcePoses& poses, const std::vector<SourceNoise>& noise,
                                          const ReferencePosture& reference, int reference_exercise, const CalibrationOptions& o) {
  double noise_rot = 0.0, noise_dist = 0.0;
  std::vector<Mat3> R_rels;
  std::vector<double> dists;
  const auto re = static_cast<std::size_t>(reference_exercise);
  const std::size_t stride = std::max<std::size_t>(1, reference.frames.size() / 60);  // ≤ 60 frames, ≤ 1770 pairs
  for (std::size_t i = 0; reference.still && i < reference.frames.size(); i += stride) {
    // (A moving "reference" shows the motion, not the noise: raising the thresholds by it
    // would throw away the exercise; a hip trial without a still start kept 7 frames.)
    const std::size_t f = reference.frames[i];
    if (poses.quality(re, f, K) <= 0.0 || poses.quality(re, f, L) <= 0.0) continue;
    const Pose& A = poses.pose(re, f, K);
    const Pose& B = poses.pose(re, f, L);
    R_rels.push_back(A.R.transpose() * B.R);
    dists.push_back((A.p - B.p).norm());
  }
  for (std::size_t a = 0; a < R_rels.size(); ++a) {
    for (std::size_t b = a + 1; b < R_rels.size(); ++b) {
      noise_rot = std::max(noise_rot, 1.2 * LogSO3(R_rels[a].transpose() * R_rels[b]).norm());
      noise_dist = std::max(noise_dist, 1.2 * std::abs(dists[a] - dists[b]));
    }
  }
  SelectionThresholds thr{std::max(o.min_rotation_change_deg * kRadPerDeg, noise_rot), std::max(o.epsilon_k_m, noise_dist), false};
  const double rho = kSelectionNoiseMultiple * RelativeRotationNoise(noise[K], noise[L]);
  if (o.frame_selection == FrameSelection::kRelativeRotation && rho > thr.rotation_rad) {
    thr.smooth = true;
    thr.rotation_rad = std::max(o.min_rotation_change_deg * kRadPerDeg, rho / std::sqrt(2.0 * static_cast<double>(kSmoothHalfWidth) + 1.0));
  }
  return thr;
}

// Per frame of exercise e with both poses: the mean relative rotation K→L over its
// neighbours within kSmoothHalfWidth frames (chordal mean), or its own when !smooth.
std::vector<Mat3> RelativeRotations(int K, int L, const SourcePoses& poses, std::size_t e, bool smooth) {
  const std::size_t n = poses.frames(e);
  std::vector<Mat3> R(n, Mat3::Identity());
  std::vector<char> valid(n, 0);
  for (std::size_t f = 0; f < n; ++f) {
    valid[f] = poses.quality(e, f, K) > 0.0 && poses.quality(e, f, L) > 0.0;
    if (valid[f]) R[f] = poses.pose(e, f, K).R.transpose() * poses.pose(e, f, L).R;
  }
  if (!smooth) return R;
  std::vector<Mat3> mean(n, Mat3::Identity());
  for (std::size_t f = 0; f < n; ++f) {
    if (!valid[f]) continue;
    Mat3 sum = Mat3::Zero();
    const std::size_t lo = f >= kSmoothHalfWidth ? f - kSmoothHalfWidth : 0, hi = std::min(n - 1, f + kSmoothHalfWidth);
    for (std::size_t k = lo; k <= hi; ++k) {
      if (valid[k]) sum += R[k];
    }
    mean[f] = Orthonormalize(sum);
  }
  return mean;
}

// The two segments' source poses in the frames that carry information, with their weights.
struct SelectedFrames {
  std::vector<Pose> XK, XL;
  std::vector<double> weights;
};

// Keeps a frame when the relative rotation (or the sensors' distance) changed by more than
// the threshold since the last kept frame; fills w->kept, valid, largest_rotation_rad.
SelectedFrames SelectInformativeFrames(int K, int L, const SourcePoses& poses, const SelectionThresholds& thr, FrameSelection selection,
                                       JointWork* w) {
  SelectedFrames s;
  std::optional<Mat3> R_rel_first;
  for (std::size_t e = 0; e < poses.X.size(); ++e) {
    const std::vector<Mat3> R_compared = RelativeRotations(K, L, poses, e, thr.smooth);
    std::optional<Mat3> R_rel_last;
    double d_last = 0.0;
    for (std::size_t f = 0; f < poses.frames(e); ++f) {
      const double qK = poses.quality(e, f, K), qL = poses.quality(e, f, L);
      if (qK <= 0.0 || qL <= 0.0) continue;
      ++w->valid;
      const Pose& A = poses.pose(e, f, K);
      const Pose& B = poses.pose(e, f, L);
      const Mat3 R_rel = A.R.transpose() * B.R;
      const double d = (A.p - B.p).norm();
      if (!R_rel_first) R_rel_first = R_rel;
      w->largest_rotation_rad = std::max(w->largest_rotation_rad, LogSO3(R_rel_first->transpose() * R_rel).norm());
      // Compared with the last kept frame, not the previous one: a slow motion sampled
      // fast would otherwise never pass the threshold (6.14 compares neighbours).
      bool keep = !R_rel_last;
      if (!keep) {
        switch (selection) {
          case FrameSelection::kRelativeRotation: keep = LogSO3(R_rel_last->transpose() * R_compared[f]).norm() > thr.rotation_rad; break;
          case FrameSelection::kSensorDistance: keep = std::abs(d - d_last) > thr.distance_m; break;
          case FrameSelection::kAll: keep = true; break;
        }
      }
      if (!keep) continue;
      R_rel_last = R_compared[f];
      d_last = d;
      w->kept[e].push_back(f);
      s.XK.push_back(A);
      s.XL.push_back(B);
      s.weights.push_back(std::min(qK, qL));
    }
  }
  return s;
}

// The principal axis of the relative rotations from the first kept frame, in K's source
// frame: the flexion axis for a knee.
Vec3 PrincipalAxis(const SelectedFrames& s) {
  Mat3 M = Mat3::Zero();
  const Mat3 R_rel0 = s.XK.front().R.transpose() * s.XL.front().R;
  for (std::size_t i = 0; i < s.XK.size(); ++i) {
    const Vec3 a = LogSO3((s.XK[i].R.transpose() * s.XL[i].R) * R_rel0.transpose());
    M += a * a.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> es(M);
  return es.eigenvectors().col(2);
}

// A given centre replaces the functional one; its gap (6.12) over the same frames says how
// well the two segments' motion agrees with it.
void UseGivenCentre(const GivenCentre& given, const Pose& X_ref_K, const Pose& X_ref_L, const SelectedFrames& s, JointWork* w) {
  const std::string functional = !w->located ? "too little rotation to locate it functionally"
                                 : w->hinge  ? "the motion alone is hinge-like"
                                             : fmt::format("the functional centre lies {} away", Mm((w->x_world_ref - given.x_world).norm()));
  w->located = w->given = true;
  w->regression = given.regression;
  w->given_description = given.description;
  w->hinge = false;
  w->bias_m = 0.0;
  w->x_world_ref = given.x_world;
  w->fit.c_sensorK = X_ref_K.Inverse() * w->x_world_ref;
  w->fit.c_sensorL = X_ref_L.Inverse() * w->x_world_ref;
  const GapStats gap = CalcJointGap(s.XK, s.XL, w->fit.c_sensorK, w->fit.c_sensorL);
  w->fit.delta_max_m = gap.delta_max_m;
  w->fit.rms_m = gap.rms_m;
  w->message = "centre from " + given.description + " in the reference posture; " + functional;
}

}  // namespace

JointWork FitFunctionalCentre(const Model& generic, int j, const std::vector<PoseSource>& src, const SourcePoses& poses,
                              const std::vector<SourceNoise>& noise, const ReferencePosture& reference, int reference_exercise,
                              const CalibrationOptions& o, const std::optional<GivenCentre>& given) {
  const Joint& joint = generic.joints()[j];
  const int K = joint.parent, L = joint.child;
  const auto& X_ref_src = poses.X_reference;
  JointWork w;
  w.kept.resize(poses.X.size());
  if (!src[K].HasPosition() || !src[L].HasPosition() || !X_ref_src[K] || !X_ref_src[L]) {
    std::vector<std::string> why;
    if (!src[K].HasPosition() || !X_ref_src[K]) why.push_back(WhyNoPosition(generic, K, src[K], reference.samples));
    if (!src[L].HasPosition() || !X_ref_src[L]) why.push_back(WhyNoPosition(generic, L, src[L], reference.samples));
    w.message = Join(why, "; ");
    if (given) {  // the landmarks still place it; no motion to compare with
      w.located = w.given = true;
      w.regression = given->regression;
      w.given_description = given->description;
      w.x_world_ref = given->x_world;
      w.message = "centre from " + given->description + " in the reference posture (no functional check: " + w.message + ")";
    }
    return w;
  }
  w.has_sources = true;
  if (noise[K].known && noise[L].known) w.marker_noise_m = std::max(noise[K].sigma_m, noise[L].sigma_m);
  const SelectionThresholds thr = NoiseRaisedThresholds(K, L, poses, noise, reference, reference_exercise, o);
  w.selection_threshold = o.frame_selection == FrameSelection::kSensorDistance ? thr.distance_m : thr.rotation_rad;
  const SelectedFrames s = SelectInformativeFrames(K, L, poses, thr, o.frame_selection, &w);
  w.fit = FitJointCentre(s.XK, s.XL, s.weights, o.singular_ratio_tolerance);
  w.located = w.fit.rank != JointCentreRank::kNone;
  w.hinge = w.fit.rank == JointCentreRank::kAxis;
  if (w.located) {
    // The model holds the centre on the parent segment: where the per-joint solution puts
    // it relative to the parent's sensors, not the midpoint with the child's prediction
    // in the reference posture (which moves it by half of that posture's gap).
    w.x_world_ref = *X_ref_src[K] * w.fit.c_sensorK;
    w.axis_sourceK = w.hinge ? Vec3(w.fit.axis_sensorK.normalized()) : PrincipalAxis(s);
    if (!w.hinge) w.bias_m = PredictedCentreBias(s.XK, s.XL, s.weights, w.fit.c_sensorK, w.fit.c_sensorL, noise[K], noise[L]).norm();
  }
  if (given) UseGivenCentre(*given, *X_ref_src[K], *X_ref_src[L], s, &w);
  return w;
}

std::string FewFramesAdvice(const JointWork& w, const Vec3& rom_deg, const CalibrationOptions& o) {
  if (rom_deg.maxCoeff() < o.min_range_of_motion_deg) return "; record a larger motion of this joint";
  // It did rotate: the frames were lost to the selection threshold, not to the motion.
  return o.frame_selection == FrameSelection::kSensorDistance
             ? fmt::format("; it rotated enough, but frames count only when the sensor distance changes by {} — lower the threshold "
                           "(--epsilon-k) or use --frame-selection rotation",
                           Mm(w.selection_threshold))
             : fmt::format("; it rotated enough, but frames count only {:.1f}° apart — lower the threshold (--min-rotation-change) "
                           "or use --frame-selection all",
                           w.selection_threshold * kDegPerRad);
}

void RejectUnmovedJoints(const Model& generic, const std::vector<JointWork>& jw, const std::vector<Vec3>& rom_deg,
                         const CalibrationOptions& o, std::vector<std::string>* warnings) {
  std::vector<std::string> unmoved;
  for (std::size_t j = 0; j < jw.size(); ++j) {
    const JointWork& w = jw[j];
    if (!w.has_sources || w.located) continue;
    const Joint& joint = generic.joints()[j];
    unmoved.push_back(fmt::format("{} ({}–{}): range of motion seen {} (largest rotation {:.1f}°), {} of {} frames informative{}",
                                  joint.name, generic.segments()[joint.parent].name, generic.segments()[joint.child].name,
                                  RomText(rom_deg[j]), w.largest_rotation_rad * kDegPerRad, w.kept_total(), w.valid,
                                  FewFramesAdvice(w, rom_deg[j], o)));
  }
  if (unmoved.empty()) return;
  if (o.unmoved_joint == UnmovedJointPolicy::kError) {
    throw InputError("too little rotation to locate the centre of " + std::to_string(unmoved.size()) + " joint(s): " +
                     Join(unmoved, "; ") + ". A centre needs rotation through >= " + fmt::format("{:.0f}", o.min_range_of_motion_deg) +
                     "° about at least two axes (thesis 6.7); record the joint moving more, or keep the generic centres with --keep-unmoved");
  }
  for (const std::string& u : unmoved) warnings->push_back("too little rotation: " + u + "; its generic centre is kept");
}

double PlaceOnAxis(const Model& generic, const std::vector<JointWork>& jw, int j, const std::vector<std::optional<Vec3>>& centres,
                   const Vec3& x, const Vec3& dv, std::string* message) {
  const Joint& joint = generic.joints()[j];
  std::optional<Vec3> prox, dist;
  std::string prox_name, dist_name;
  const int pj = generic.segments()[joint.parent].parent_joint;
  if (pj >= 0 && jw[pj].located && !jw[pj].hinge && centres[pj]) {
    prox = centres[pj];
    prox_name = generic.joints()[pj].name;
  }
  const auto& cj = generic.segments()[joint.child].child_joints;
  if (cj.size() == 1 && jw[cj[0]].located && !jw[cj[0]].hinge && centres[cj[0]]) {
    dist = centres[cj[0]];
    dist_name = generic.joints()[cj[0]].name;
  }
  if (prox && dist) {
    *message = "moved about one axis only; centre placed on the axis nearest the line " + prox_name + "–" + dist_name;
    return ClosestPointOnLine(x, dv, *prox, *dist - *prox);
  }
  if (prox || dist) {
    *message = "moved about one axis only; centre placed on the axis nearest " + (prox ? prox_name : dist_name);
    return -dv.dot(x - (prox ? *prox : *dist)) / dv.squaredNorm();
  }
  *message = "moved about one axis only; no neighbouring centre, so the axis point nearest both sensors is used";
  return 0.0;
}

void PlaceHingeCentres(const Model& generic, const SourcePoses& poses, std::vector<JointWork>* joints, std::vector<std::string>* warnings) {
  std::vector<JointWork>& jw = *joints;
  std::vector<std::optional<Vec3>> centres(jw.size());
  for (std::size_t j = 0; j < jw.size(); ++j) {
    if (jw[j].located) centres[j] = jw[j].x_world_ref;
  }
  for (std::size_t j = 0; j < jw.size(); ++j) {
    JointWork& w = jw[j];
    if (!w.hinge) continue;
    const Joint& joint = generic.joints()[j];
    const Pose& XK = *poses.X_reference[joint.parent];
    // The world motion of the centre (parent side) per unit step along the null vector.
    const Vec3 dv = XK.R * w.fit.axis_sensorK;
    const double mu = PlaceOnAxis(generic, jw, static_cast<int>(j), centres, w.x_world_ref, dv, &w.message);
    w.fit.c_sensorK += mu * w.fit.axis_sensorK;
    w.fit.c_sensorL += mu * w.fit.axis_sensorL;
    w.x_world_ref = XK * w.fit.c_sensorK;
    warnings->push_back(joint.name + ": " + w.message +
                        "; add rotation about a second axis (≈ 10°, thesis 9.5) to locate its centre along the axis");
  }
}

HipJoints FindHipJoints(const Model& generic) {
  HipJoints h;
  const auto& hips = generic.segments()[generic.root()].child_joints;
  if (hips.size() == 2) {
    const bool first_left = generic.joints()[hips[0]].X_parent_jointP.p.x() <= generic.joints()[hips[1]].X_parent_jointP.p.x();
    h.left = first_left ? hips[0] : hips[1];
    h.right = first_left ? hips[1] : hips[0];
  }
  return h;
}

ReferenceGeometry MakeReferenceGeometry(const Model& generic, const std::vector<JointWork>& jw, const std::vector<PoseSource>& src,
                                        const SourcePoses& poses, const ReferencePosture& reference, const Mat3& R_heading,
                                        LateralAxis lateral) {
  const std::size_t nseg = generic.segments().size(), nj = generic.joints().size(), ns = generic.sensors().size();
  const auto& X_ref_src = poses.X_reference;
  ReferenceGeometry geo;
  geo.x_joint_world.resize(nj);
  geo.lateral_ref_world.resize(nseg);
  geo.p_sensor_world.resize(ns);
  geo.R_sensor_world.resize(ns);
  geo.R_upright_fallback = R_heading;
  for (std::size_t j = 0; j < nj; ++j) {
    if (jw[j].located) geo.x_joint_world[j] = jw[j].x_world_ref;
  }
  const auto long_bone = [&](int g) {
    const Segment& s = generic.segments()[g];
    return s.parent_joint >= 0 && s.child_joints.size() == 1;
  };
  if (lateral == LateralAxis::kFunctionalAxis) {
    for (std::size_t j = 0; j < nj; ++j) {
      const Joint& joint = generic.joints()[j];
      if (!jw[j].located || !long_bone(joint.parent) || !long_bone(joint.child)) continue;
      if (!X_ref_src[joint.parent] || jw[j].axis_sourceK.squaredNorm() == 0.0) continue;  // a landmark centre without motion
      const Vec3 a = X_ref_src[joint.parent]->R * jw[j].axis_sourceK;
      geo.lateral_ref_world[joint.parent] = a;
      geo.lateral_ref_world[joint.child] = a;
    }
  }
  for (std::size_t s = 0; s < ns; ++s) {
    const Sample& ref = reference.samples[s];
    if (!ref.valid()) continue;
    if (MeasuresPosition(generic.sensors()[s].kind)) geo.p_sensor_world[s] = ref.p_world;
    if (MeasuresOrientation(generic.sensors()[s].kind)) geo.R_sensor_world[s] = ref.R_world;
  }
  const int root = generic.root();
  const PoseSource& rs = src[root];
  if (rs.HasPosition() && X_ref_src[root]) {
    Vec3 c_generic = Vec3::Zero();
    if (rs.kind == SourceKind::kCluster) {
      for (int s : rs.markers) c_generic += generic.sensors()[s].X_segment_sensor.p / static_cast<double>(rs.markers.size());
    } else {
      c_generic = generic.sensors()[rs.kind == SourceKind::kSensor ? rs.sensor : rs.position_sensor].X_segment_sensor.p;
    }
    geo.p_root_fallback = X_ref_src[root]->p - R_heading * c_generic;
  }
  return geo;
}

SubjectModel BuildSubjectModel(const Model& generic, const Model& placements, const ReferenceGeometry& geo, const Vec3& up,
                               HipJoints hip) {
  const std::size_t nseg = generic.segments().size(), nj = generic.joints().size();
  KinematicsData generic_ref(generic);
  CalcForwardKinematics(generic, State::Reference(generic), generic_ref);

  const bool hips = hip.left >= 0 && hip.right >= 0 && geo.x_joint_world[hip.left] && geo.x_joint_world[hip.right];
  Mat3 R_lat = geo.R_upright_fallback;
  if (hips) {
    if (auto R = UprightFrame(*geo.x_joint_world[hip.right] - *geo.x_joint_world[hip.left], up)) R_lat = *R;
  }
  const Vec3 v = R_lat.col(0);  // lateral, left to right
  const auto lateral_for = [&](std::size_t g) {
    if (!geo.lateral_ref_world[g]) return v;
    const Vec3 a = *geo.lateral_ref_world[g];
    return a.dot(v) < 0.0 ? Vec3(-a) : a;
  };

  SubjectModel out;
  out.X_world_segment.resize(nseg);
  out.x_joint_world.resize(nj);
  out.length_calibrated.assign(nseg, 0);
  // The pelvis: origin midway between the hips, 3-axis up (6.4).
  out.X_world_segment[0].R = R_lat;
  out.X_world_segment[0].p = hips ? Vec3(0.5 * (*geo.x_joint_world[hip.left] + *geo.x_joint_world[hip.right]))
                                  : geo.p_root_fallback.value_or(Vec3::Zero());
  for (std::size_t j = 0; j < nj; ++j) {  // parents before children
    const Joint& joint = generic.joints()[j];
    const Pose& X_P = out.X_world_segment[joint.parent];
    const Vec3 x = geo.x_joint_world[j] ? *geo.x_joint_world[j] : X_P * joint.X_parent_jointP.p;
    out.x_joint_world[j] = x;
    Pose& X_C = out.X_world_segment[joint.child];
    X_C.p = x;  // origin at the proximal joint
    const Segment& seg = generic.segments()[joint.child];
    const Mat3 fallback = R_lat * generic_ref.X_world_segment[joint.child].R;
    if (seg.child_joints.empty()) {
      X_C.R = FrameFromAxes(up, lateral_for(joint.child), fallback);  // feet: 3-axis up
    } else if (seg.child_joints.size() == 1 && geo.x_joint_world[j] && geo.x_joint_world[seg.child_joints[0]]) {
      const Vec3 e3 = (x - *geo.x_joint_world[seg.child_joints[0]]).normalized();  // distal → proximal
      X_C.R = FrameFromAxes(e3, lateral_for(joint.child), fallback);
    } else {
      X_C.R = fallback;  // joints not located: the generic orientation, heading-aligned
    }
  }

  ModelSpec spec = ToSpec(generic);
  for (std::size_t j = 0; j < nj; ++j) {
    const Joint& joint = generic.joints()[j];
    const Pose& X_P = out.X_world_segment[joint.parent];
    const Pose& X_C = out.X_world_segment[joint.child];
    spec.joints[j].X_parent_jointP = {Orthonormalize(X_P.R.transpose() * X_C.R), X_P.R.transpose() * (out.x_joint_world[j] - X_P.p)};
    spec.joints[j].X_child_jointC = Pose::Identity();
  }
  for (std::size_t g = 0; g < nseg; ++g) {
    const Segment& seg = generic.segments()[g];
    if (seg.child_joints.empty()) continue;  // feet: the generic (given) length
    spec.segments[g].length_m.reset();      // BuildModel derives it from the joints (6.5)
    bool all = seg.parent_joint < 0 || geo.x_joint_world[seg.parent_joint].has_value();
    for (int cj : seg.child_joints) all = all && geo.x_joint_world[cj].has_value();
    out.length_calibrated[g] = all ? 1 : 0;
  }
  for (std::size_t s = 0; s < generic.sensors().size(); ++s) {
    const Pose& X_seg = out.X_world_segment[generic.sensors()[s].segment];
    Pose X = placements.sensors()[s].X_segment_sensor;
    if (geo.p_sensor_world[s]) X.p = X_seg.R.transpose() * (*geo.p_sensor_world[s] - X_seg.p);  // (6.13)
    if (geo.R_sensor_world[s]) X.R = Orthonormalize(X_seg.R.transpose() * *geo.R_sensor_world[s]);
    spec.sensors[s].X_segment_sensor = X;
  }
  out.model = BuildModel(spec);
  return out;
}

std::vector<Vec3> FunctionalAxesWorld(const Model& generic, const std::vector<JointWork>& jw, const SourcePoses& poses) {
  // They turn with their parent segment. A hinge's is the parent's view of its null
  // vector, the direction its centre was moved along.
  std::vector<Vec3> axis_world(jw.size(), Vec3::UnitX());
  const auto& X_ref_src = poses.X_reference;
  for (std::size_t j = 0; j < jw.size(); ++j) {
    const Joint& joint = generic.joints()[j];
    if (jw[j].hinge) {
      axis_world[j] = (X_ref_src[joint.parent]->R * jw[j].fit.axis_sensorK).normalized();
    } else if (jw[j].located && X_ref_src[joint.parent]) {
      axis_world[j] = X_ref_src[joint.parent]->R * jw[j].axis_sourceK;
    }
  }
  return axis_world;
}

bool HeldInRefinement(const JointWork& w, const CalibrationOptions& o) {
  return w.located && (w.given || (!w.hinge && !o.refine_centres));
}

std::vector<std::pair<std::size_t, std::size_t>> InformativeFrames(const std::vector<JointWork>& jw,
                                                                    const std::vector<ExerciseSamples>& ex) {
  std::vector<std::pair<std::size_t, std::size_t>> picks;
  for (std::size_t e = 0; e < ex.size(); ++e) {
    std::vector<char> keep(ex[e].num_frames(), 0);
    for (const JointWork& w : jw) {
      for (std::size_t f : w.kept[e]) keep[f] = 1;
    }
    for (std::size_t f = 0; f < keep.size(); ++f) {
      if (keep[f]) picks.emplace_back(e, f);
    }
  }
  return picks;
}

namespace {

// The reference posture first, then the informative frames thinned evenly to the cap.
std::vector<std::vector<Sample>> RefinementFrames(const std::vector<JointWork>& jw, const std::vector<ExerciseSamples>& ex,
                                                  const ReferencePosture& reference, int max_frames) {
  const std::vector<std::pair<std::size_t, std::size_t>> picks = InformativeFrames(jw, ex);
  const std::size_t cap = static_cast<std::size_t>(max_frames - 1);
  std::vector<std::vector<Sample>> frames{reference.samples};
  for (std::size_t i = 0; i < picks.size() && cap > 0; ++i) {
    // Bresenham-style thinning keeps the first and spreads the rest evenly.
    if (picks.size() > cap && (i * cap) / picks.size() == ((i + 1) * cap) / picks.size()) continue;
    const auto sp = ex[picks[i].first].frame(picks[i].second);
    frames.emplace_back(sp.begin(), sp.end());
  }
  return frames;
}

// What the refinement may move: every located centre (held ones by a point constraint,
// hinges by the hinge rule), and every sensor the frames see.
void FreeParametersAndConstraints(const Model& generic, const std::vector<JointWork>& jw, const std::vector<Vec3>& axis_world,
                                  const CalibrationOptions& o, RefineProblem* prob) {
  const std::size_t nj = generic.joints().size(), ns = generic.sensors().size();
  prob->joint_basis.resize(nj);
  // (Fixing a hinge's position along the axis in the parent's working frame would not
  // hold it: that frame can turn against the sensors.)
  for (std::size_t j = 0; j < nj; ++j) {
    if (!jw[j].located) continue;
    prob->joint_basis[j] = Mat3::Identity();
    // A held centre stays where the method put it relative to the reference posture's
    // sensors. (Held fixed on its parent segment instead, it would slide with the
    // segment's working frame while the sensor placements move.)
    if (HeldInRefinement(jw[j], o)) prob->point_constraints.push_back({static_cast<int>(j), jw[j].x_world_ref});
    if (!jw[j].hinge) continue;
    HingeConstraint h;
    h.joint = static_cast<int>(j);
    h.axis_world = axis_world[j].normalized();
    const int pj = generic.segments()[generic.joints()[j].parent].parent_joint;
    if (pj >= 0 && jw[pj].located && !jw[pj].hinge) h.proximal = pj;
    const auto& cj = generic.segments()[generic.joints()[j].child].child_joints;
    if (cj.size() == 1 && jw[cj[0]].located && !jw[cj[0]].hinge) h.distal = cj[0];
    if (h.proximal >= 0 || h.distal >= 0) prob->hinge_constraints.push_back(h);
  }
  prob->sensor_position_free.assign(ns, 0);
  prob->sensor_rotation_free.assign(ns, 0);
  for (std::size_t s = 0; s < ns; ++s) {
    bool any = false;
    for (const auto& fr : prob->frames) any = any || fr[s].valid();
    prob->sensor_position_free[s] = any && MeasuresPosition(generic.sensors()[s].kind);
    prob->sensor_rotation_free[s] = any && MeasuresOrientation(generic.sensors()[s].kind);
  }
}

// Back to the frames of method.md §2, from the refined reference posture: the refined
// centres (held ones where the method put them, hinges again on their axis by the rule)
// and sensor poses.
ReferenceGeometry GeometryAfterRefinement(const Model& generic, const std::vector<JointWork>& jw, const std::vector<Vec3>& axis_world,
                                          const CalibrationOptions& o, const RefineProblem& prob, const RefineResult& rr,
                                          const ReferenceGeometry& before) {
  const std::size_t nj = generic.joints().size(), ns = generic.sensors().size();
  KinematicsData d(rr.model);
  CalcForwardKinematics(rr.model, rr.states[0], d);
  ReferenceGeometry geo = before;
  for (std::size_t j = 0; j < nj; ++j) {
    if (jw[j].located) geo.x_joint_world[j] = HeldInRefinement(jw[j], o) ? jw[j].x_world_ref : JointCentre(d, static_cast<int>(j));
  }
  for (std::size_t s = 0; s < ns; ++s) {
    const Pose X = SensorPose(rr.model, d, static_cast<int>(s));
    if (prob.sensor_position_free[s]) geo.p_sensor_world[s] = X.p;
    if (prob.sensor_rotation_free[s]) geo.R_sensor_world[s] = X.R;
  }
  if (before.p_root_fallback) geo.p_root_fallback = d.X_world_segment[0].p;
  for (std::size_t j = 0; j < nj; ++j) {
    if (!jw[j].hinge) continue;
    std::string unused;
    const Vec3 a = axis_world[j].normalized();
    geo.x_joint_world[j] =
        *geo.x_joint_world[j] + PlaceOnAxis(generic, jw, static_cast<int>(j), geo.x_joint_world, *geo.x_joint_world[j], a, &unused) * a;
  }
  return geo;
}

void Summarise(const RefineResult& rr, const ResidualStats& before, const ResidualStats& after, int frames, RefinementSummary* rs) {
  rs->ran = true;
  rs->iterations = rr.iterations;
  rs->frames = frames;
  rs->parameters = rr.parameters;
  rs->cost_before = rr.cost_before;
  rs->cost_after = rr.cost_after;
  rs->rms_position_before_m = before.rms_position_m;
  rs->rms_position_after_m = after.rms_position_m;
  rs->rms_orientation_before_deg = before.rms_orientation_rad * kDegPerRad;
  rs->rms_orientation_after_deg = after.rms_orientation_rad * kDegPerRad;
  rs->note = rr.termination;
  rs->converged = rr.converged;
}

}  // namespace

void RefineCalibration(const Model& generic, const std::vector<ExerciseSamples>& ex, const ReferencePosture& reference,
                       const std::vector<JointWork>& jw, const std::vector<Vec3>& axis_world, const CalibrationOptions& o,
                       HipJoints hips, ReferenceGeometry* geo, SubjectModel* sm, CalibrationResult* res) {
  bool any_located = false;
  for (const JointWork& w : jw) any_located = any_located || w.located;
  RefinementSummary& rs = res->refinement;
  if (!o.refine) {
    rs.note = "off";
    return;
  }
  if (!any_located) {
    rs.note = "not run: no joint centre was located, so there is nothing to refine";
    return;
  }
  RefineProblem prob;
  prob.frames = RefinementFrames(jw, ex, reference, o.refine_max_frames);
  prob.sigma_position_m = o.position_sigma_m;
  prob.sigma_orientation_rad = o.orientation_sigma_deg * kRadPerDeg;
  prob.max_iterations = o.refine_max_iterations;
  if (o.refine_progress) prob.progress = [&](const RefineProgress& p) { o.refine_progress(p.iteration, p.max_iterations); };
  for (const auto& fr : prob.frames) prob.states.push_back(EstimatePostureFromSamples(sm->model, fr));
  prob.states = FitPostures(sm->model, prob.frames, std::move(prob.states), prob.sigma_position_m, prob.sigma_orientation_rad,
                            o.refine_max_iterations);
  const ResidualStats before = CalcResidualStats(sm->model, prob.frames, prob.states);
  FreeParametersAndConstraints(generic, jw, axis_world, o, &prob);
  const RefineResult rr = Refine(sm->model, prob);
  Summarise(rr, before, CalcResidualStats(rr.model, prob.frames, rr.states), static_cast<int>(prob.frames.size()), &rs);
  if (!rr.converged) {
    res->warnings.push_back(fmt::format(
        "the refinement did not converge within {} iterations (the last one still moved a parameter by {:.3f} mm or mrad); "
        "raise --refine-iterations, or use --no-refine for the per-joint solution",
        o.refine_max_iterations, rr.last_step * 1e3));
  }
  const ReferenceGeometry geo2 = GeometryAfterRefinement(generic, jw, axis_world, o, prob, rr, *geo);
  *sm = BuildSubjectModel(generic, rr.model, geo2, o.up_world.normalized(), hips);
  for (std::size_t s = 0; s < generic.sensors().size(); ++s) {
    if (prob.sensor_position_free[s]) geo->p_sensor_world[s] = geo2.p_sensor_world[s];
    if (prob.sensor_rotation_free[s]) geo->R_sensor_world[s] = geo2.R_sensor_world[s];
  }
}

namespace {

// A joint's axis through its centre, pointing to the subject's right (the pelvis 1-axis).
JointAxis AxisOf(const SubjectModel& sm, int j, const Vec3& axis_world) {
  const Joint& joint = sm.model.joints()[j];
  JointAxis axis;
  Vec3 d_world = axis_world.normalized();
  if (d_world.dot(sm.X_world_segment[0].R.col(0)) < 0.0) d_world = -d_world;
  axis.direction_world = d_world;
  axis.point_world = sm.x_joint_world[j];
  axis.direction_parent = sm.X_world_segment[joint.parent].R.transpose() * d_world;
  axis.point_parent = joint.X_parent_jointP.p;
  return axis;
}

}  // namespace

void ReportJoints(const SubjectModel& sm, const std::vector<JointWork>& jw, const std::vector<Vec3>& axis_world,
                  const std::vector<Vec3>& rom, const std::vector<Vec3>& x_before, CalibrationResult* res) {
  const Model& model = sm.model;
  for (std::size_t j = 0; j < jw.size(); ++j) {
    const Joint& joint = model.joints()[j];
    const JointWork& w = jw[j];
    JointCalibration jc;
    jc.name = joint.name;
    jc.parent = model.segments()[joint.parent].name;
    jc.child = model.segments()[joint.child].name;
    jc.c_parent = joint.X_parent_jointP.p;
    jc.c_child = joint.X_child_jointC.p;
    jc.c_world_reference = sm.x_joint_world[j];
    jc.c_sensorK = w.fit.c_sensorK;
    jc.c_sensorL = w.fit.c_sensorL;
    jc.singular_values = w.fit.singular_values;
    jc.delta_max_m = w.fit.delta_max_m;
    jc.rms_m = w.fit.rms_m;
    jc.frames_valid = w.valid;
    for (const auto& k : w.kept) jc.frames_used_per_exercise.push_back(static_cast<int>(k.size()));
    jc.frames_used = w.kept_total();
    jc.range_of_motion_deg = rom[j];
    jc.marker_noise_m = w.marker_noise_m;
    jc.centre_bias_m = w.bias_m;
    jc.refinement_shift_m = (sm.x_joint_world[j] - x_before[j]).norm();
    jc.method = w.given ? w.given_description : !w.located ? "generic" : w.hinge ? "functional (hinge axis)" : "functional";
    if (w.given) {
      jc.verdict = w.regression ? JointVerdict::kFromRegression : JointVerdict::kFromLandmarks;
      jc.message = w.message;
    } else if (!w.has_sources) {
      jc.verdict = JointVerdict::kNotLocated;
      jc.message = w.message;
      res->warnings.push_back(joint.name + " not located, generic centre kept: " + w.message);
    } else if (!w.located) {
      jc.verdict = JointVerdict::kTooLittleRotation;
      jc.message = fmt::format("largest rotation seen {:.1f}°; record a larger motion of {}", w.largest_rotation_rad * kDegPerRad, joint.name);
    } else if (w.hinge) {
      jc.verdict = JointVerdict::kHingeAxisUsed;
      jc.message = w.message;
      jc.axis = AxisOf(sm, static_cast<int>(j), axis_world[j]);
    } else {
      jc.verdict = JointVerdict::kOk;
      jc.message = fmt::format("centre located from {} frames", jc.frames_used);
    }
    if (w.located && !w.given && !w.hinge && w.fit.singular_values(5) > 0.0) {
      // The residual per coordinate of (6.6) over the weakest singular value: the standard
      // deviation of the solution along its least determined direction.
      jc.centre_uncertainty_m = jc.rms_m / std::sqrt(3.0) / w.fit.singular_values(5);
    }
    // Every joint's principal rotation axis is reported, not only a hinge's.
    if (w.located && !jc.axis && w.axis_sourceK.squaredNorm() > 0.0) jc.axis = AxisOf(sm, static_cast<int>(j), axis_world[j]);
    res->joints.push_back(std::move(jc));
  }
}

void ReportSegmentsSensorsExercises(const Model& generic, const SubjectModel& sm, const std::vector<PoseSource>& src,
                                    const ReferenceGeometry& geo, const ReferencePosture& reference,
                                    const std::vector<JointWork>& jw, const std::vector<ExerciseSamples>& ex, CalibrationResult* res) {
  const Model& model = sm.model;
  for (std::size_t g = 0; g < model.segments().size(); ++g) {
    SegmentCalibration sc;
    sc.name = model.segments()[g].name;
    sc.length_m = model.segments()[g].length_m;
    sc.length_calibrated = sm.length_calibrated[g] != 0;
    const Segment& seg = generic.segments()[g];
    std::vector<int> ends = seg.child_joints;
    if (seg.parent_joint >= 0 && !ends.empty()) ends.insert(ends.begin(), seg.parent_joint);
    std::vector<std::string> missing;
    for (int j : ends) {
      if (!jw[j].located) missing.push_back(generic.joints()[j].name);
    }
    if (ends.empty() || missing.size() == ends.size()) {
      sc.length_note = "generic";
    } else if (!missing.empty()) {
      sc.length_note = "partly generic: " + Join(missing) + " not located";
    }
    sc.pose_source = DescribeSource(generic, src[g]);
    res->segments.push_back(std::move(sc));
  }
  for (std::size_t s = 0; s < model.sensors().size(); ++s) {
    SensorCalibration sc;
    sc.name = model.sensors()[s].name;
    sc.segment = model.segments()[model.sensors()[s].segment].name;
    sc.X_segment_sensor = model.sensors()[s].X_segment_sensor;
    sc.position_calibrated = geo.p_sensor_world[s].has_value();
    sc.orientation_calibrated = geo.R_sensor_world[s].has_value();
    sc.reference_frames = reference.count[s];
    // An orientation sensor's position on the segment is not observable: the generic one is kept.
    if (model.sensors()[s].kind == SensorKind::kOrientation) sc.position_calibrated = false;
    res->sensors.push_back(std::move(sc));
  }
  for (std::size_t e = 0; e < ex.size(); ++e) {
    ExerciseSummary& sum = res->exercises[e];
    for (const JointWork& w : jw) sum.frames_used_per_joint.push_back(static_cast<int>(w.kept[e].size()));
    sum.initial_state = ex[e].num_frames() > 0 ? EstimatePostureFromSamples(model, ex[e].frame(0)) : State::Reference(model);
  }
}

}  // namespace kinefit::calib
