#include "kinefit/motion/gait_events.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>

namespace kinefit {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// The mean of a[f] - b[f] over the frames where both are finite; zero when there is none.
Vec3 MeanDifference(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  Vec3 sum = Vec3::Zero();
  int n = 0;
  for (std::size_t f = 0; f < a.size() && f < b.size(); ++f) {
    if (!a[f].allFinite() || !b[f].allFinite()) continue;
    sum += a[f] - b[f];
    ++n;
  }
  return n ? Vec3(sum / n) : Vec3::Zero();
}

// (point - pelvis)·axis per frame; NaN where either is missing.
std::vector<double> Along(const std::vector<Vec3>& point, const std::vector<Vec3>& pelvis, const Vec3& axis, double sign) {
  std::vector<double> x(point.size(), kNaN);
  for (std::size_t f = 0; f < point.size() && f < pelvis.size(); ++f) {
    if (point[f].allFinite() && pelvis[f].allFinite()) x[f] = sign * (point[f] - pelvis[f]).dot(axis);
  }
  return x;
}

// The maxima of x, each the largest value of a run above mean + h that is entered from
// and left to below mean − h (hysteresis h = 0.2 SD: noise around the mean makes no
// extra runs; a run cut by the trial's ends or a gap is not a whole swing and counts
// not). Times are refined by the parabola through the peak and its neighbours.
std::vector<double> SwingMaxima(const std::vector<double>& x, const std::vector<double>& time) {
  double sum = 0.0, sum2 = 0.0;
  int n = 0;
  for (double v : x) {
    if (!std::isfinite(v)) continue;
    sum += v;
    sum2 += v * v;
    ++n;
  }
  std::vector<double> peaks;
  if (n < 3) return peaks;
  const double mean = sum / n, sd = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
  if (!(sd > 0.0)) return peaks;
  const double h = 0.2 * sd;
  enum { kUnknown, kLow, kHigh } state = kUnknown;
  std::size_t best = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double v = x[i];
    if (!std::isfinite(v)) {
      state = kUnknown;
      continue;
    }
    if (state == kHigh && v > x[best]) best = i;
    if (v < mean - h) {
      if (state == kHigh) {
        double t = time[best];
        if (best > 0 && best + 1 < x.size() && std::isfinite(x[best - 1]) && std::isfinite(x[best + 1])) {
          const double a = x[best - 1], b = x[best], c = x[best + 1], curvature = a - 2.0 * b + c;
          if (curvature < 0.0) {
            const double offset = std::clamp(0.5 * (a - c) / curvature, -0.5, 0.5);
            const double dt = offset > 0 ? time[best + 1] - time[best] : time[best] - time[best - 1];
            t += offset * dt;
          }
        }
        peaks.push_back(t);
      }
      state = kLow;
    } else if (v > mean + h && state == kLow) {
      state = kHigh;
      best = i;
    }
  }
  return peaks;
}

bool Contains(const std::string& s, std::string_view what) { return s.find(what) != std::string::npos; }

// 0 left, 1 right, -1 neither, from a segment name (LFoot, calcn_l, left_foot, r_toes).
int SideOf(const std::string& name) {
  if (name.size() > 1 && std::isupper(static_cast<unsigned char>(name[1]))) {
    if (name[0] == 'L') return 0;
    if (name[0] == 'R') return 1;
  }
  const std::string l = Lower(name);
  if (l.starts_with("l_") || l.starts_with("left") || l.ends_with("_l") || l.ends_with("left")) return 0;
  if (l.starts_with("r_") || l.starts_with("right") || l.ends_with("_r") || l.ends_with("right")) return 1;
  return -1;
}

bool IsFoot(const std::string& name) {
  const std::string l = Lower(name);
  return Contains(l, "foot") || Contains(l, "calcn") || Contains(l, "toe");
}

}  // namespace

std::string_view ToString(GaitSide side) { return side == GaitSide::kLeft ? "left" : "right"; }

std::vector<TrialEvent> DetectGaitEvents(const GaitTracks& t, std::vector<std::string>* warnings) {
  std::vector<TrialEvent> events;
  auto warn = [&](const std::string& w) {
    if (warnings) warnings->push_back(w);
    return events;
  };
  // Up: from the feet to the pelvis; forward: heel → toe, across up.
  const Vec3 up_sum = MeanDifference(t.pelvis, t.heel[0]) + MeanDifference(t.pelvis, t.heel[1]);
  if (up_sum.norm() < 1e-3) return warn("gait events: the heels are not below the pelvis");
  const Vec3 up = up_sum.normalized();
  Vec3 forward = MeanDifference(t.toe[0], t.heel[0]) + MeanDifference(t.toe[1], t.heel[1]);
  forward -= forward.dot(up) * up;
  if (forward.norm() < 1e-3) return warn("gait events: the toes are not in front of the heels");
  forward.normalize();
  for (int side = 0; side < 2; ++side) {
    const std::string context = side == 0 ? "Left" : "Right";
    for (double s : SwingMaxima(Along(t.heel[side], t.pelvis, forward, 1.0), t.time_s)) events.push_back({context, "Foot Strike", s});
    for (double s : SwingMaxima(Along(t.toe[side], t.pelvis, forward, -1.0), t.time_s)) events.push_back({context, "Foot Off", s});
  }
  std::sort(events.begin(), events.end(), [](const TrialEvent& a, const TrialEvent& b) { return a.time_s < b.time_s; });
  if (events.empty()) warn("gait events: the feet do not swing forward and back relative to the pelvis");
  return events;
}

bool GaitTracksFromModel(const Model& model, const std::vector<double>& time_s, const std::vector<std::vector<Pose>>& X,
                         GaitTracks* tracks, std::string* why) {
  const auto& segments = model.segments();
  if (X.empty() || time_s.size() != X.size()) {
    *why = "no frames";
    return false;
  }
  int root = -1;
  for (std::size_t s = 0; s < segments.size() && root < 0; ++s) {
    const int pj = segments[s].parent_joint;
    if (pj < 0 || model.joints()[static_cast<std::size_t>(pj)].parent < 0) root = static_cast<int>(s);
  }
  if (root < 0) {
    *why = "the model has no root segment";
    return false;
  }
  GaitTracks out;
  out.time_s = time_s;
  out.pelvis.resize(X.size());
  for (std::size_t f = 0; f < X.size(); ++f) out.pelvis[f] = X[f][static_cast<std::size_t>(root)].p;
  for (int side = 0; side < 2; ++side) {
    std::vector<int> feet;
    for (std::size_t s = 0; s < segments.size(); ++s) {
      if (IsFoot(segments[s].name) && SideOf(segments[s].name) == side) feet.push_back(static_cast<int>(s));
    }
    // The foot's parent joint: that of the foot segment whose parent is no foot segment.
    int joint = -1;
    std::vector<std::pair<int, int>> points;  // (segment, sensor)
    for (int s : feet) {
      const int pj = segments[static_cast<std::size_t>(s)].parent_joint;
      const int parent = pj < 0 ? -1 : model.joints()[static_cast<std::size_t>(pj)].parent;
      if (pj >= 0 && std::find(feet.begin(), feet.end(), parent) == feet.end()) joint = pj;
      for (int k : model.SensorsOn(s)) points.emplace_back(s, k);
    }
    const std::string side_name(ToString(static_cast<GaitSide>(side)));
    if (points.size() < 2 || joint < 0) {
      *why = "the " + side_name + " foot has fewer than two sensors (or no foot segment named foot, calcn or toe)";
      return false;
    }
    auto world = [&](std::size_t f, std::pair<int, int> p) {
      return Vec3(X[f][static_cast<std::size_t>(p.first)] * model.sensors()[static_cast<std::size_t>(p.second)].X_segment_sensor.p);
    };
    const Joint& j = model.joints()[static_cast<std::size_t>(joint)];
    const Vec3 centre = j.parent < 0 ? j.X_parent_jointP.p : Vec3(X[0][static_cast<std::size_t>(j.parent)] * j.X_parent_jointP.p);
    std::size_t toe = 0, heel = 0;
    for (std::size_t k = 1; k < points.size(); ++k) {
      if ((world(0, points[k]) - centre).norm() > (world(0, points[toe]) - centre).norm()) toe = k;
    }
    const Vec3 along = (world(0, points[toe]) - centre).normalized();
    for (std::size_t k = 1; k < points.size(); ++k) {
      if ((world(0, points[k]) - centre).dot(along) < (world(0, points[heel]) - centre).dot(along)) heel = k;
    }
    if (heel == toe) {
      *why = "the " + side_name + " foot's sensors do not span heel to toe";
      return false;
    }
    out.heel[side].resize(X.size());
    out.toe[side].resize(X.size());
    for (std::size_t f = 0; f < X.size(); ++f) {
      out.heel[side][f] = world(f, points[heel]);
      out.toe[side][f] = world(f, points[toe]);
    }
  }
  *tracks = std::move(out);
  return true;
}

std::vector<GaitCycle> GaitCyclesFromEvents(const std::vector<TrialEvent>& events, GaitSide side, double t0, double t1) {
  const std::string context(ToString(side));
  std::vector<double> strikes, offs;
  for (const TrialEvent& e : events) {
    if (Lower(e.context) != context) continue;
    const std::string label = Lower(e.label);
    if (Contains(label, "strike")) strikes.push_back(e.time_s);
    else if (Contains(label, "off")) offs.push_back(e.time_s);
  }
  std::sort(strikes.begin(), strikes.end());
  std::sort(offs.begin(), offs.end());
  constexpr double kEps = 1e-9;
  std::vector<GaitCycle> cycles;
  for (std::size_t k = 0; k + 1 < strikes.size(); ++k) {
    const double a = strikes[k], b = strikes[k + 1];
    if (a < t0 - kEps || b > t1 + kEps || !(b > a)) continue;
    const auto off = std::upper_bound(offs.begin(), offs.end(), a);
    cycles.push_back({a, off != offs.end() && *off < b ? *off : kNaN, b});
  }
  return cycles;
}

}  // namespace kinefit
