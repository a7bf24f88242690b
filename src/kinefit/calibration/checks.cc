// The checks that keep a bad calibration from saying "ok" (steps.h): rigid clusters,
// left/right sides, segment lengths, informative frames, predicted uncertainty, gaps.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "kinefit/calibration/steps.h"
#include "kinefit/common/text.h"
#include "kinefit/kinematics/forward_kinematics.h"

namespace kinefit::calib {

std::vector<ClusterDeformation> DropDeformedClusterFrames(const Model& generic, const std::vector<PoseSource>& sources,
                                                          const std::vector<ExerciseSamples>& exercises, double limit_m,
                                                          SourcePoses* poses) {
  std::vector<ClusterDeformation> out;
  for (std::size_t g = 0; g < sources.size(); ++g) {
    const PoseSource& src = sources[g];
    if (src.kind != SourceKind::kCluster) continue;
    const std::size_t n = src.markers.size();
    for (std::size_t e = 0; e < exercises.size(); ++e) {
      ClusterDeformation d;
      d.segment = static_cast<int>(g);
      d.exercise = e;
      for (std::size_t f = 0; f < exercises[e].num_frames(); ++f) {
        const auto frame = exercises[e].frame(f);
        double worst = 0.0;
        std::size_t wa = 0, wb = 0;
        for (std::size_t a = 0; a < n; ++a) {
          const Sample& A = frame[src.markers[a]];
          if (!A.valid()) continue;
          for (std::size_t b = a + 1; b < n; ++b) {
            const Sample& B = frame[src.markers[b]];
            if (!B.valid()) continue;
            const double change = std::abs((A.p_world - B.p_world).norm() - (src.p_cluster[a] - src.p_cluster[b]).norm());
            if (change > worst) {
              worst = change;
              wa = a;
              wb = b;
            }
          }
        }
        if (worst <= limit_m) continue;
        if (d.frames == 0) d.first_s = exercises[e].time_s[f];
        d.last_s = exercises[e].time_s[f];
        ++d.frames;
        if (worst > d.largest_m) {
          d.largest_m = worst;
          d.pair = generic.sensors()[src.markers[wa]].name + "–" + generic.sensors()[src.markers[wb]].name;
        }
        poses->q[e][f * poses->num_segments + g] = 0.0;  // not a rigid body in this frame
      }
      if (d.frames > 0) out.push_back(d);
    }
  }
  return out;
}

namespace {

void Downgrade(JointCalibration* jc, JointVerdict v, const std::string& why) {
  if (!IsTrusted(jc->verdict)) return;  // the first failed check names the verdict
  jc->verdict = v;
  jc->message = why + (jc->message.empty() ? "" : " (" + jc->message + ")");
}

// Pairs of joints that are mirror images in the generic model (left, right), by their
// positions in its reference posture (1-axis lateral, left to right).
std::vector<std::pair<int, int>> MirroredJoints(const Model& generic) {
  KinematicsData d(generic);
  CalcForwardKinematics(generic, State::Reference(generic), d);
  std::vector<std::pair<int, int>> pairs;
  const int nj = static_cast<int>(generic.joints().size());
  for (int j = 0; j < nj; ++j) {
    for (int k = 0; k < nj; ++k) {
      const Vec3 a = JointCentre(d, j), b = JointCentre(d, k);
      if (a.x() < -0.01 && std::abs(a.x() + b.x()) < 1e-3 && (a.tail<2>() - b.tail<2>()).norm() < 1e-3) pairs.emplace_back(j, k);
    }
  }
  return pairs;
}

}  // namespace

namespace {
constexpr double kNoisyMarkers = 1.5;
}  // namespace

double CentreBiasLeft(const JointCalibration& jc, const CalibrationOptions& o) {
  // The refinement with refine_centres fits the orientations of all its frames together
  // with the centre, which removes most of it (at 3 mm noise the hips 2–3 mm off after
  // it, 4–6 mm before).
  return o.refine && o.refine_centres ? 0.0 : jc.centre_bias_m;
}

double VouchedCentreError(const JointCalibration& jc) {
  // The per-joint solution takes the noisy segment orientations as exact, which biases it
  // by centre_bias_m (second order in the noise, noise.cc) besides its random error of
  // standard deviation centre_uncertainty_m along the weakest direction: 2 of those cover
  // ≈ 95 % of it, so the error stays within |bias| + 2 u. The bias is kept in the bound
  // even after refine_centres: how much of it the refinement removes is not predicted
  // (at 3 mm noise one knee stayed 6.9 mm off, against a predicted bias of 17 mm).
  return jc.centre_bias_m + 2.0 * jc.centre_uncertainty_m;
}

namespace {

// Rigid clusters: a marker whose distances to its cluster's others change is mislabelled.
void CheckClusters(const Model& generic, const std::vector<JointWork>& jw, const std::vector<ClusterDeformation>& deformed,
                   CalibrationResult* res) {
  std::vector<JointCalibration>& joints = res->joints;
  const auto touches = [&](std::size_t j, int segment) {
    return generic.joints()[j].parent == segment || generic.joints()[j].child == segment;
  };
  for (const ClusterDeformation& d : deformed) {
    const std::string what = fmt::format(
        "the markers of {} are not rigid in {} frame(s) of {} ({:.2f}–{:.2f} s; {} changed by up to {}): swapped or wrong labels? "
        "Those frames were left out",
        generic.segments()[d.segment].name, d.frames, res->exercises[d.exercise].name, d.first_s, d.last_s, d.pair, Mm(d.largest_m));
    res->warnings.push_back(what);
    for (std::size_t j = 0; j < joints.size(); ++j) {
      if (touches(j, d.segment) && jw[j].located) Downgrade(&joints[j], JointVerdict::kMarkersInconsistent, what);
    }
  }
}

void CheckSides(const Model& generic, const SubjectModel& sm, const std::vector<JointWork>& jw,
                const std::optional<Mat3>& R_heading_measured, CalibrationResult* res) {
  std::vector<JointCalibration>& joints = res->joints;
  // Left and right: measured against the heading of the base segment's own sensors, not
  // against the hip line (which a swapped leg turns with it).
  if (R_heading_measured) {
    const Vec3 lateral = R_heading_measured->col(0);
    KinematicsData d(generic);
    CalcForwardKinematics(generic, State::Reference(generic), d);
    for (const auto& [l, r] : MirroredJoints(generic)) {
      if (!jw[l].located || !jw[r].located) continue;
      const double generic_m = (JointCentre(d, r) - JointCentre(d, l)).x();
      const double seen_m = (sm.x_joint_world[r] - sm.x_joint_world[l]).dot(lateral);
      if (seen_m >= 0.3 * generic_m) continue;
      const std::string why = fmt::format(
          "implausible sides: {} lies {} to the right of {} (generic model: {}); are left and right sensors swapped, or "
          "a cluster mapped to the wrong leg?",
          generic.joints()[r].name, Mm(seen_m), generic.joints()[l].name, Mm(generic_m));
      Downgrade(&joints[l], JointVerdict::kImplausible, why);
      Downgrade(&joints[r], JointVerdict::kImplausible, why);
    }
  }
}

void CheckLengths(const Model& generic, const SubjectModel& sm, const std::vector<JointWork>& jw, const CalibrationOptions& o,
                  CalibrationResult* res) {
  std::vector<JointCalibration>& joints = res->joints;
  // Segment lengths against the generic model's.
  for (std::size_t g = 0; g < generic.segments().size(); ++g) {
    const Segment& seg = generic.segments()[g];
    if (seg.child_joints.empty() || generic.segments()[g].length_m <= 0.0) continue;
    std::vector<int> ends = seg.child_joints;
    if (seg.parent_joint >= 0) ends.push_back(seg.parent_joint);
    bool any = false;
    for (int j : ends) any = any || jw[j].located;
    if (!any) continue;
    const double length = sm.model.segments()[g].length_m, ratio = length / seg.length_m;
    if (ratio >= o.min_length_ratio && ratio <= o.max_length_ratio) continue;
    const std::string why = fmt::format("implausible length: {} is {} long, {:.2f} × the generic model's {} (bounds {:.2f}–{:.2f})",
                                        seg.name, Mm(length), ratio, Mm(seg.length_m), o.min_length_ratio, o.max_length_ratio);
    for (int j : ends) {
      if (jw[j].located) Downgrade(&joints[j], JointVerdict::kImplausible, why);
    }
  }
}

// Informative frames, range of motion, predicted uncertainty and noise bias, gaps.
void CheckFits(const std::vector<JointWork>& jw, const CalibrationOptions& o, CalibrationResult* res) {
  std::vector<JointCalibration>& joints = res->joints;
  for (std::size_t j = 0; j < joints.size(); ++j) {
    JointCalibration& jc = joints[j];
    if (!jw[j].has_sources || !jw[j].located) continue;
    const bool functional = !jw[j].given;
    if (functional && jc.frames_used < o.min_informative_frames) {
      Downgrade(&jc, JointVerdict::kFewFrames,
                fmt::format("only {} informative frames (at least {} needed){}", jc.frames_used, o.min_informative_frames,
                            FewFramesAdvice(jw[j], jc.range_of_motion_deg, o)));
    }
    if (jc.verdict == JointVerdict::kOk && jc.range_of_motion_deg.maxCoeff() < o.min_range_of_motion_deg) {
      Downgrade(&jc, JointVerdict::kUncertain,
                fmt::format("range of motion only {} (< {:.0f}° about every axis); record larger motions", RomText(jc.range_of_motion_deg),
                            o.min_range_of_motion_deg));
    }
    if (jc.verdict == JointVerdict::kOk && jc.centre_uncertainty_m > o.max_centre_uncertainty_m) {
      Downgrade(&jc, JointVerdict::kUncertain,
                fmt::format("the motion leaves the centre uncertain by ±{} (limit {}); add rotation about the other axes",
                            Mm(jc.centre_uncertainty_m), Mm(o.max_centre_uncertainty_m)));
    }
    const double vouched_m = VouchedCentreError(jc);
    // Marker noise beyond what the limits were set for (1.5 × position_sigma_m; at 1 mm
    // the knees' ≈ 3 mm bias is part of the documented 5 mm accuracy), a bias larger than
    // the random error (what the noise, not the motion, costs; --refine-centres avoids
    // it), and a bound beyond the limit: a failed check.
    const double bias_m = CentreBiasLeft(jc, o);
    const bool noisy = jc.marker_noise_m > kNoisyMarkers * o.position_sigma_m;
    if (jc.verdict == JointVerdict::kOk && noisy && bias_m > jc.centre_uncertainty_m && vouched_m > o.max_centre_uncertainty_m) {
      Downgrade(&jc, JointVerdict::kNoiseBias,
                fmt::format("the marker noise ({} per coordinate, from the clusters' rigid-fit residuals) pulls the per-joint centre "
                            "by about {} towards the sensors, ±{} besides: it can be vouched for to {} only (limit {}); use "
                            "--refine-centres, which fits the segment orientations together with the centre, or larger marker clusters",
                            Mm(jc.marker_noise_m), Mm(bias_m), Mm(jc.centre_uncertainty_m), Mm(vouched_m),
                            Mm(o.max_centre_uncertainty_m)));
    }
    if (jc.frames_used > 0 && (jc.rms_m > o.max_gap_rms_m || jc.delta_max_m > o.max_gap_m)) {
      Downgrade(&jc, JointVerdict::kLargeGap,
                fmt::format("the two segments disagree about the centre by {} RMS, {} at most (limits {}, {}): a marker slipped or is "
                            "mislabelled in some frames?",
                            Mm(jc.rms_m), Mm(jc.delta_max_m), Mm(o.max_gap_rms_m), Mm(o.max_gap_m)));
    }
  }
}

}  // namespace

void CheckJoints(const Model& generic, const SubjectModel& sm, const std::vector<JointWork>& jw,
                 const std::vector<ClusterDeformation>& deformed, const std::optional<Mat3>& R_heading_measured,
                 const CalibrationOptions& o, CalibrationResult* res) {
  CheckClusters(generic, jw, deformed, res);
  CheckSides(generic, sm, jw, R_heading_measured, res);
  CheckLengths(generic, sm, jw, o, res);
  CheckFits(jw, o, res);
}

void CollectProblems(const std::vector<JointWork>& jw, const CalibrationOptions& o, CalibrationResult* res) {
  const bool generic_accepted = o.unmoved_joint == UnmovedJointPolicy::kKeepGeneric;
  bool any_located = false;
  for (const JointWork& w : jw) any_located = any_located || w.located;
  for (const JointCalibration& c : res->joints) {
    if (IsTrusted(c.verdict)) continue;
    const bool generic_kept = c.verdict == JointVerdict::kTooLittleRotation || c.verdict == JointVerdict::kNotLocated;
    if (generic_kept && generic_accepted) continue;
    res->problems.push_back(c.name + ": " + std::string(ToString(c.verdict)) + " — " + c.message);
  }
  if (!any_located && !generic_accepted) {
    res->problems.push_back("no joint centre was located: the model keeps the generic geometry");
  }
  if (res->refinement.ran && !res->refinement.converged) {
    res->problems.push_back("the refinement did not converge within " + std::to_string(o.refine_max_iterations) + " iterations");
  }
}

}  // namespace kinefit::calib
