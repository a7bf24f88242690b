// SimbodyBaseline: a kinefit Model as a Simbody MultibodySystem solved by SimTK::Assembler.
// Written from Simbody 3.7's public headers (Assembler.h, AssemblyCondition_Markers.h,
// AssemblyCondition_OrientationSensors.h, MobilizedBody_*.h).
#include "simbody_baseline.h"

#include <Simbody.h>

#include <limits>
#include <vector>

#include "kinefit/model/model.h"

namespace kinefit::bench {
namespace {

SimTK::Vec3 ToSimTK(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
// kinefit's R_A_B and Simbody's Rotation R_AB are the same matrix (columns = B's axes in A).
SimTK::Mat33 ToMat33(const Mat3& R) {
  SimTK::Mat33 m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = R(i, j);
  return m;
}
SimTK::Rotation ToRotation(const Mat3& R) { return SimTK::Rotation(ToMat33(R), true); }  // already orthonormal
SimTK::Transform ToTransform(const Pose& X) { return {ToRotation(X.R), ToSimTK(X.p)}; }
Pose ToPose(const SimTK::Transform& X) {
  Pose out;
  for (int i = 0; i < 3; ++i) {
    out.p(i) = X.p()[i];
    for (int j = 0; j < 3; ++j) out.R(i, j) = X.R().asMat33()(i, j);
  }
  return out;
}

}  // namespace

struct SimbodyBaseline::Impl {
  const Model& model;
  SimbodyBaselineOptions options;
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  std::vector<SimTK::MobilizedBody> mobods;  // per segment (handles; the matter subsystem owns them)
  std::unique_ptr<SimTK::Assembler> assembler;
  SimTK::Markers* markers = nullptr;              // owned by the assembler
  SimTK::OrientationSensors* osensors = nullptr;  // owned by the assembler
  std::vector<int> marker_sensor, osensor_sensor;  // observation index → model sensor
  SimTK::Array_<SimTK::Vec3> marker_obs;
  SimTK::Array_<SimTK::Rotation> osensor_obs;
  SimTK::State state;  // quaternion state, for Reset
  bool first_frame = true;

  Impl(const Model& m, const SimbodyBaselineOptions& o) : model(m), options(o) {
    // Mass properties do not enter assembly but must be valid: 1 kg, a small isotropic inertia.
    const SimTK::Body::Rigid body(SimTK::MassProperties(1.0, SimTK::Vec3(0), SimTK::UnitInertia(0.01)));
    mobods.resize(model.segments().size());
    for (std::size_t s = 0; s < model.segments().size(); ++s) {
      const Segment& seg = model.segments()[s];
      if (seg.parent_joint < 0) {
        // The root: X_GB = X_FM with F = Ground and M = the body frame, so q is X_world_root.
        mobods[s] = SimTK::MobilizedBody::Free(matter.updGround(), SimTK::Transform(), body, SimTK::Transform());
      } else {
        const Joint& j = model.joints()[seg.parent_joint];
        // Inboard frame F on the parent = the parent's joint frame, outboard frame M on the
        // child = the child's joint frame, so the ball's R_FM is kinefit's R_jointP_jointC.
        mobods[s] = SimTK::MobilizedBody::Ball(mobods[j.parent], ToTransform(j.X_parent_jointP), body,
                                               ToTransform(j.X_child_jointC));
      }
    }
    system.realizeTopology();
    state = system.getDefaultState();

    assembler = std::make_unique<SimTK::Assembler>(system);
    assembler->setAccuracy(options.accuracy);
    // Per-sensor weights are all 1 and each condition's goal is Σ w·e² / (2 Σ w) (the
    // Assembler's definition), so the total goal is
    //   W_M Σ|Δp|² / (2 N_M) + W_O Σ angle² / (2 N_O).
    // W_M = 1 keeps the markers' goal in m² (unit marker weights); W_O = (N_O / N_M)(σp/σo)²
    // then makes the total (σp² / 2N_M) · [Σ|Δp|²/σp² + Σ angle²/σo²]: proportional to
    // kinefit's LM cost, so both have the same minimiser.
    auto markers_owned = std::make_unique<SimTK::Markers>();
    auto osensors_owned = std::make_unique<SimTK::OrientationSensors>();
    for (std::size_t k = 0; k < model.sensors().size(); ++k) {
      const Sensor& sensor = model.sensors()[k];
      const SimTK::MobilizedBodyIndex b = mobods[sensor.segment].getMobilizedBodyIndex();
      if (MeasuresPosition(sensor.kind)) {
        markers_owned->addMarker(sensor.name, b, ToSimTK(sensor.X_segment_sensor.p), 1.0);
        marker_sensor.push_back(static_cast<int>(k));
      }
      if (MeasuresOrientation(sensor.kind)) {
        osensors_owned->addOSensor(sensor.name, b, ToRotation(sensor.X_segment_sensor.R), 1.0);
        osensor_sensor.push_back(static_cast<int>(k));
      }
    }
    // Observation k is marker (sensor) k; the order must exist before the first frame's
    // observations are moved in (an empty order means the identity).
    markers_owned->defineObservationOrder(SimTK::Array_<SimTK::Markers::MarkerIx>());
    osensors_owned->defineObservationOrder(SimTK::Array_<SimTK::OrientationSensors::OSensorIx>());
    const double n_m = static_cast<double>(marker_sensor.size()), n_o = static_cast<double>(osensor_sensor.size());
    const double ratio = options.position_sigma_m / options.orientation_sigma_rad;
    // An empty condition would divide by Σ w = 0: add only the ones with sensors.
    if (n_m > 0) {
      markers = markers_owned.release();
      assembler->adoptAssemblyGoal(markers, 1.0);
    }
    if (n_o > 0) {
      osensors = osensors_owned.release();
      assembler->adoptAssemblyGoal(osensors, n_m > 0 ? (n_o / n_m) * ratio * ratio : 1.0);
    }
    marker_obs.resize(marker_sensor.size());
    osensor_obs.resize(osensor_sensor.size());
    Reset(State::Reference(model));
  }

  void Reset(const State& s) {
    for (std::size_t k = 0; k < mobods.size(); ++k) {
      const Segment& seg = model.segments()[k];
      if (seg.parent_joint < 0)
        mobods[k].setQToFitTransform(state, ToTransform(RootPose(model, s)));
      else
        mobods[k].setQToFitRotation(state, ToRotation(s.R_jointP_jointC[seg.parent_joint]));
    }
    assembler->setInternalState(state);  // converts to Euler angles, as the Assembler works
    first_frame = true;
  }

  SimbodyFrameReport Solve(double time_s, const std::vector<Sample>& samples, std::vector<Pose>& X_world_segment) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t o = 0; o < marker_sensor.size(); ++o) {
      const Sample& x = samples[marker_sensor[o]];
      marker_obs[o] = x.valid() ? ToSimTK(x.p_world) : SimTK::Vec3(nan);  // NaN: ignored this frame
    }
    for (std::size_t o = 0; o < osensor_sensor.size(); ++o) {
      const Sample& x = samples[osensor_sensor[o]];
      osensor_obs[o] = x.valid() ? ToRotation(x.R_world) : SimTK::Rotation(SimTK::Mat33(nan), true);
    }
    if (markers) markers->moveAllObservations(marker_obs);
    if (osensors) osensors->moveAllObservations(osensor_obs);

    const int grad_before = assembler->getNumGoalGradientEvals();
    const int goal_before = assembler->getNumGoalEvals();
    SimbodyFrameReport r;
    if (first_frame) {
      // Like OpenSim: a full assembly for the first frame, tracking after it. The
      // counters restart when assemble() initialises the Assembler.
      r.goal = assembler->assemble();
      r.gradient_evaluations = assembler->getNumGoalGradientEvals();
      r.goal_evaluations = assembler->getNumGoalEvals();
      first_frame = false;
    } else {
      r.goal = assembler->track(time_s);
      r.gradient_evaluations = assembler->getNumGoalGradientEvals() - grad_before;
      r.goal_evaluations = assembler->getNumGoalEvals() - goal_before;
    }
    const SimTK::State& solved = assembler->getInternalState();
    for (std::size_t k = 0; k < mobods.size(); ++k) X_world_segment[k] = ToPose(mobods[k].getBodyTransform(solved));
    return r;
  }
};

SimbodyBaseline::SimbodyBaseline(const Model& model, const SimbodyBaselineOptions& options)
    : impl_(std::make_unique<Impl>(model, options)) {}
SimbodyBaseline::~SimbodyBaseline() = default;
SimbodyBaseline::SimbodyBaseline(SimbodyBaseline&&) noexcept = default;
SimbodyBaseline& SimbodyBaseline::operator=(SimbodyBaseline&&) noexcept = default;

void SimbodyBaseline::Reset(const State& state) { impl_->Reset(state); }

SimbodyFrameReport SimbodyBaseline::Solve(double time_s, const std::vector<Sample>& samples,
                                          std::vector<Pose>& X_world_segment) {
  return impl_->Solve(time_s, samples, X_world_segment);
}

}  // namespace kinefit::bench
