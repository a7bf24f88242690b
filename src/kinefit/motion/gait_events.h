// Gait events and cycles (docs/report.md, "Gait cycles"): foot strikes and foot offs per
// side, from a recording's own events (C3D EVENT/EVENTS: "Left"/"Right", "Foot Strike"/
// "Foot Off") or, when it has none, detected from the feet's motion relative to the
// pelvis (Zeni, Richards & Higginson 2008, Gait & Posture 27: foot strike where the heel
// is farthest in front of the pelvis, foot off where the toe is farthest behind it; the
// same on a treadmill and overground, since only the motion relative to the pelvis counts).
#pragma once

#include <string>
#include <vector>

#include "kinefit/math/pose.h"
#include "kinefit/model/model.h"
#include "kinefit/motion/measurements.h"

namespace kinefit {

enum class GaitSide { kLeft, kRight };
std::string_view ToString(GaitSide side);  // "left", "right"

// World trajectories for the detection, one entry per frame of `time_s`; a point that is
// not finite is missing in that frame.
struct GaitTracks {
  std::vector<double> time_s;
  std::vector<Vec3> pelvis;                    // any point fixed to the pelvis
  std::vector<Vec3> heel[2], toe[2];           // [GaitSide]: rear-most and front-most foot point
};

// Foot strikes ("Foot Strike") and foot offs ("Foot Off") with context "Left"/"Right",
// by time. Up is the mean direction from the heels to the pelvis, forward the mean
// heel→toe direction across it; an extremum counts only when the signal swings through
// its mean on both sides of it (so noise and the trial's ends make no events). Fewer than
// two strikes per side give no cycles; `warnings` says why nothing was found.
std::vector<TrialEvent> DetectGaitEvents(const GaitTracks& tracks, std::vector<std::string>* warnings = nullptr);

// The tracks from a tracked model: per side, the foot segments (names with "foot",
// "calcn" or "toe", on the left by an "L" prefix before a capital, "l_"/"left" prefix or
// "_l"/"left" suffix; likewise right) and their sensors; the toe is the sensor farthest
// from the foot's parent joint, the heel the one farthest behind that joint along the
// joint→toe direction (at the first frame). The pelvis point is the root segment's origin.
// X_world_segment[f][s]. Returns false (reason in `why`) when a side has no foot with
// two sensors.
bool GaitTracksFromModel(const Model& model, const std::vector<double>& time_s,
                         const std::vector<std::vector<Pose>>& X_world_segment, GaitTracks* tracks, std::string* why);

// One stride: from a foot strike to the next strike of the same foot.
struct GaitCycle {
  double strike_s = 0.0, foot_off_s = 0.0, next_strike_s = 0.0;  // foot_off_s NaN when no foot off between
  double stride_s() const { return next_strike_s - strike_s; }
};

// The strides of `side` from events (contexts and labels compared case-insensitively;
// "Foot Strike"/"Heel Strike" and "Foot Off"/"Toe Off"), within [t0, t1].
std::vector<GaitCycle> GaitCyclesFromEvents(const std::vector<TrialEvent>& events, GaitSide side, double t0, double t1);

}  // namespace kinefit
