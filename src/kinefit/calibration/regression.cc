// Hip centres by regression on pelvic landmarks (steps.h, HipCentreByRegression).
// Coefficients as published (Harrington 2007, Davis 1991 as in Plug-in Gait, Bell 1990),
// in millimetres in the ISB pelvis frame: 1 anterior, 2 superior, 3 to the right.
#include <fmt/format.h>

#include <cmath>

#include "kinefit/calibration/steps.h"
#include "kinefit/common/error.h"

namespace kinefit::calib {

Pose PelvisFrameIsb(const Vec3& left_asis, const Vec3& right_asis, const Vec3& psis_mid) {
  const Vec3 origin = 0.5 * (left_asis + right_asis);
  const Vec3 z = (right_asis - left_asis).normalized();
  Vec3 x = origin - psis_mid;
  x = (x - x.dot(z) * z).normalized();
  Pose X;
  X.p = origin;
  X.R.col(0) = x;
  X.R.col(1) = z.cross(x);
  X.R.col(2) = z;
  return X;
}

Vec3 HipCentreInPelvisIsb(HipRegression method, double side, double pw_m, double pd_m, double leg_length_m, double marker_radius_m) {
  const double PW = pw_m * 1e3, PD = pd_m * 1e3, LL = leg_length_m * 1e3;  // the regressions are in mm
  Vec3 c_mm = Vec3::Zero();
  switch (method) {
    case HipRegression::kHarrington2007:
      c_mm.x() = -0.24 * PD - 9.9;
      if (leg_length_m > 0.0) {
        c_mm.y() = -0.16 * PW - 0.04 * LL - 7.1;
        c_mm.z() = side * (0.28 * PD + 0.16 * PW + 7.9);
      } else {
        c_mm.y() = -0.30 * PW - 10.9;
        c_mm.z() = side * (0.33 * PW + 7.3);
      }
      break;
    case HipRegression::kBell1990:
      c_mm = Vec3(-0.19 * PW, -0.30 * PW, side * 0.36 * PW);
      break;
    case HipRegression::kDavis1991: {
      const double theta = 0.5, beta = 0.314;  // rad, Plug-in Gait's values (28.6°, 18°)
      const double C = 0.115 * LL - 15.3;
      const double asis_trochanter = 0.1288 * LL - 48.56 + marker_radius_m * 1e3;
      c_mm.x() = C * std::cos(theta) * std::sin(beta) - asis_trochanter * std::cos(beta);
      c_mm.y() = -C * std::cos(theta) * std::cos(beta) - asis_trochanter * std::sin(beta);
      c_mm.z() = side * (0.5 * PW - C * std::sin(theta));
      break;
    }
  }
  return c_mm * 1e-3;
}

GivenCentre HipCentreByRegression(const Model& generic, const RegressionCentre& rc, const ReferencePosture& reference,
                                  const std::string& reference_text) {
  const HipJoints hips = FindHipJoints(generic);
  const int j = generic.FindJoint(rc.joint);
  if (j < 0 || (j != hips.left && j != hips.right)) {
    throw InputError("regression centre: '" + rc.joint + "' is not a hip (a joint of the root segment " +
                     generic.segments()[generic.root()].name + ")");
  }
  const auto marker = [&](const std::string& name) {
    const int s = generic.FindSensor(name);
    if (s < 0 || generic.sensors()[s].kind != SensorKind::kPosition) {
      throw InputError("regression centre of " + rc.joint + ": '" + name + "' is not a position sensor (marker) of model '" +
                       generic.name() + "'; name the ASIS and PSIS markers (--pelvis-landmarks LASI,RASI,LPSI,RPSI)");
    }
    if (!reference.samples[s].valid()) {
      throw InputError("regression centre of " + rc.joint + ": marker " + name + " has no valid sample in the reference posture (" +
                       reference_text + ")");
    }
    return reference.samples[s].p_world;
  };
  if (rc.psis.empty() || rc.psis.size() > 2) {
    throw InputError("regression centre of " + rc.joint + ": give one or two PSIS (sacral) markers, got " + std::to_string(rc.psis.size()));
  }
  if (rc.method == HipRegression::kDavis1991 && !(rc.leg_length_m > 0.0)) {
    throw InputError("regression centre of " + rc.joint + ": Davis 1991 needs the leg length (--leg-length-mm, ASIS to medial malleolus)");
  }
  const Vec3 l = marker(rc.left_asis), r = marker(rc.right_asis);
  Vec3 psis = Vec3::Zero();
  for (const std::string& p : rc.psis) psis += marker(p) / static_cast<double>(rc.psis.size());
  const Pose X_world_pelvis = PelvisFrameIsb(l, r, psis);
  const double pw = (r - l).norm(), pd = (X_world_pelvis.p - psis).norm();
  const double side = j == hips.right ? 1.0 : -1.0;
  GivenCentre g;
  g.x_world = X_world_pelvis * HipCentreInPelvisIsb(rc.method, side, pw, pd, rc.leg_length_m, rc.marker_radius_m);
  g.description = fmt::format("regression {} (pelvis width {}, depth {}{})", ToString(rc.method), Mm(pw), Mm(pd),
                              rc.leg_length_m > 0.0 ? ", leg length " + Mm(rc.leg_length_m) : "");
  g.regression = true;
  return g;
}

}  // namespace kinefit::calib
