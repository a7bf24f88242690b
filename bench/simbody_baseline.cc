// SimbodyBaseline: a kinefit Model as a Simbody MultibodySystem solved by SimTK::Assembler.
// Written from Simbody 3.7's public headers (Assembler.h, AssemblyCondition_Markers.h,
// AssemblyCondition_OrientationSensors.h, MobilizedBody_*.h).
#include "simbody_baseline.h"

#include <Simbody.h>

#include <algorithm>
#include <array>
#include <limits>
#include <stdexcept>
#include <string>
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

// A kinefit Function as a SimTK::Function of the mobilizer's q (FunctionBased axes).
// The Assembler realizes positions only, which need values and first derivatives: it
// never asked for order 2 in the agreement tests (checked by aborting in that branch,
// 2026-12-18). FunctionBased still declares order 2 for velocity-level terms, so it is
// given by central differences of the exact first derivative rather than left wrong.
class WrappedFunction : public SimTK::Function {
 public:
  WrappedFunction(const Function& f, int n) : f_(f), n_(n) {
    if (n > 8) throw std::runtime_error("SimbodyBaseline: a transform axis function of more than 8 coordinates");
  }
  SimTK::Real calcValue(const SimTK::Vector& x) const override {
    double a[8];
    Load(x, a);
    return f_.Evaluate(a, nullptr);
  }
  SimTK::Real calcDerivative(const SimTK::Array_<int>& components, const SimTK::Vector& x) const override {
    double a[8], d[8];
    Load(x, a);
    if (components.size() == 1) {
      f_.Evaluate(a, d);
      return d[components[0]];
    }
    if (components.size() == 2) {
      const double h = 1e-6, a0 = a[components[1]];
      double dp[8], dm[8];
      a[components[1]] = a0 + h;
      f_.Evaluate(a, dp);
      a[components[1]] = a0 - h;
      f_.Evaluate(a, dm);
      return (dp[components[0]] - dm[components[0]]) / (2 * h);
    }
    return 0.0;
  }
  int getArgumentSize() const override { return n_; }
  int getMaxDerivativeOrder() const override { return 2; }
  SimTK::Function* clone() const override { return new WrappedFunction(*this); }

 private:
  void Load(const SimTK::Vector& x, double* a) const {
    for (int i = 0; i < n_; ++i) a[i] = x[i];
  }
  const Function& f_;  // the Model's, which outlives the baseline
  int n_;
};

bool IsIdentityDrive(const TransformAxis& t) { return t.coordinates.size() == 1 && t.function.IsIdentity(); }
bool IsZero(const TransformAxis& t) { return t.function.IsConstant() && t.function.coefficients()[0] == 0.0; }

// A rotation whose columns are (a, b, a×b): maps Simbody's x, y, z axes onto kinefit's.
Mat3 FrameFromAxes(const Vec3& a, const Vec3& b) {
  Mat3 R;
  R.col(0) = a;
  R.col(1) = b;
  R.col(2) = a.cross(b);
  return R;
}

// The six axes for MobilizedBody::FunctionBased, which needs each triple (rotations,
// translations) independent. An axis whose function is constant zero moves nothing, so
// such axes are replaced by a completion of the others to a basis (kinefit's planar joint,
// say, leaves its unused rotation slots on z, the axis of its driven one).
std::array<Vec3, 6> FunctionBasedAxes(const Joint& j) {
  std::array<Vec3, 6> out;
  for (std::size_t first : {std::size_t{0}, std::size_t{3}}) {
    std::vector<Vec3> basis;  // orthonormal, spanning the axes kept so far
    auto add = [&](const Vec3& a) {
      Vec3 v = a;
      for (const Vec3& b : basis) v -= v.dot(b) * b;
      if (v.norm() < 1e-6) return false;
      basis.push_back(v.normalized());
      return true;
    };
    for (std::size_t i = first; i < first + 3; ++i) {
      out[i] = j.transform[i].axis;
      if (!IsZero(j.transform[i])) add(out[i]);
    }
    for (std::size_t i = first; i < first + 3; ++i) {
      if (!IsZero(j.transform[i])) continue;
      for (int k = 0; k < 3; ++k) {
        if (add(Vec3::Unit(k))) {
          out[i] = Vec3::Unit(k);
          break;
        }
      }
    }
  }
  return out;
}

// The native Simbody mobilizer kinds a spatial-transform joint maps onto exactly, given a
// rotation R (F = jointP·R, M = jointC·R) that carries Simbody's axes onto the joint's:
// Pin about z, Slider along x, Universal about x then y, Gimbal x-y-z body-fixed. Any
// joint whose other axes are not zero or whose drives are not identities is FunctionBased.
enum class Mobilizer { kWeld, kPin, kSlider, kUniversal, kGimbal, kBall, kFree, kFunctionBased };

Mobilizer NativeMobilizer(const Joint& j, Mat3& R) {
  const auto& t = j.transform;
  auto zero = [&](std::initializer_list<int> slots) {
    for (int i : slots)
      if (!IsZero(t[static_cast<std::size_t>(i)])) return false;
    return true;
  };
  auto orthonormal = [](const Vec3& a, const Vec3& b) { return std::abs(a.dot(b)) < 1e-12; };
  switch (j.type) {
    case JointType::kBall: return Mobilizer::kBall;
    case JointType::kFree: return Mobilizer::kFree;
    case JointType::kWeld: return Mobilizer::kWeld;
    case JointType::kRevolute:
      if (IsIdentityDrive(t[0]) && zero({1, 2, 3, 4, 5})) {
        R = FrameFromAxes(t[1].axis, t[2].axis);  // (o1, o2, a): z ↦ a
        if ((R.col(2) - t[0].axis).norm() < 1e-12) return Mobilizer::kPin;
      }
      break;
    case JointType::kPrismatic:
      if (IsIdentityDrive(t[3]) && zero({0, 1, 2, 4, 5})) {
        const Vec3 a = t[3].axis, o = a.unitOrthogonal();
        R = FrameFromAxes(a, o);
        return Mobilizer::kSlider;
      }
      break;
    case JointType::kUniversal:
      if (IsIdentityDrive(t[0]) && IsIdentityDrive(t[1]) && zero({2, 3, 4, 5}) && orthonormal(t[0].axis, t[1].axis)) {
        R = FrameFromAxes(t[0].axis, t[1].axis);
        return Mobilizer::kUniversal;
      }
      break;
    case JointType::kGimbal:
      if (IsIdentityDrive(t[0]) && IsIdentityDrive(t[1]) && IsIdentityDrive(t[2]) && zero({3, 4, 5}) &&
          orthonormal(t[0].axis, t[1].axis) && (t[0].axis.cross(t[1].axis) - t[2].axis).norm() < 1e-12) {
        R = FrameFromAxes(t[0].axis, t[1].axis);
        return Mobilizer::kGimbal;
      }
      break;
    default: break;
  }
  return j.velocity_coordinates.empty() ? Mobilizer::kWeld : Mobilizer::kFunctionBased;
}

}  // namespace

struct SimbodyBaseline::Impl {
  const Model& model;
  SimbodyBaselineOptions options;
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  std::vector<SimTK::MobilizedBody> mobods;  // per segment (handles; the matter subsystem owns them)
  std::vector<Mobilizer> kinds;               // per segment: its parent joint's mobilizer
  struct Lock { SimTK::MobilizedBodyIndex mobod; int q; };
  struct Restriction { SimTK::MobilizedBodyIndex mobod; int q; double lo, hi; };
  std::vector<Lock> locked;
  std::vector<Restriction> restricted;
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
    if (!model.couplers().empty()) {
      // A coupler would be a SimTK::Constraint::CoordinateCoupler; not built yet.
      throw std::runtime_error("SimbodyBaseline: model '" + model.name() + "' has coordinate couplers (e.g. '" +
                               model.couplers()[0].name + "'), which the Simbody baseline does not support");
    }
    mobods.resize(model.segments().size());
    kinds.resize(model.segments().size());
    for (std::size_t s = 0; s < model.segments().size(); ++s) {
      const Segment& seg = model.segments()[s];
      const int ji = seg.parent_joint < 0 ? kRootJoint : seg.parent_joint;
      const Joint& j = model.joint(ji);
      SimTK::MobilizedBody& parent = j.parent < 0 ? matter.updGround() : mobods[static_cast<std::size_t>(j.parent)];
      mobods[s] = MakeMobilizer(parent, j, body, kinds[s]);
      // Locked coordinates are held by the Assembler; clamped ones restricted to their
      // range, as OpenSim's InverseKinematicsSolver does.
      if (kinds[s] == Mobilizer::kBall || kinds[s] == Mobilizer::kFree) continue;
      for (std::size_t k = 0; k < j.velocity_coordinates.size(); ++k) {
        const Coordinate& c = model.coordinates()[static_cast<std::size_t>(j.velocity_coordinates[k])];
        if (c.locked) locked.push_back({mobods[s].getMobilizedBodyIndex(), static_cast<int>(k)});
        if (c.clamped) restricted.push_back({mobods[s].getMobilizedBodyIndex(), static_cast<int>(k), c.range_min, c.range_max});
      }
    }
    system.realizeTopology();
    state = system.getDefaultState();

    assembler = std::make_unique<SimTK::Assembler>(system);
    assembler->setAccuracy(options.accuracy);
    for (const auto& l : locked) assembler->lockQ(l.mobod, SimTK::MobilizerQIndex(l.q));
    for (const auto& r : restricted) assembler->restrictQ(r.mobod, SimTK::MobilizerQIndex(r.q), r.lo, r.hi);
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

  // The joint of segment k (kRootJoint for the root).
  int JointOf(std::size_t k) const {
    const int pj = model.segments()[k].parent_joint;
    return pj < 0 ? kRootJoint : pj;
  }

  // kinefit → Simbody: Ball/Free q fit to the joint's rotation/transform (Simbody picks
  // its own quaternion or Euler angles); the others' q are the joint's independent
  // coordinates in order (the X_FM frames make Simbody's axes kinefit's).
  void Reset(const State& s) {
    for (std::size_t k = 0; k < mobods.size(); ++k) {
      const int ji = JointOf(k);
      const Joint& j = model.joint(ji);
      switch (kinds[k]) {
        case Mobilizer::kWeld: break;
        case Mobilizer::kBall: mobods[k].setQToFitRotation(state, ToRotation(JointRotation(s, ji))); break;
        case Mobilizer::kFree: mobods[k].setQToFitTransform(state, ToTransform(JointTransform(model, s, ji))); break;
        default:
          for (std::size_t c = 0; c < j.velocity_coordinates.size(); ++c) {
            // A locked coordinate is held where kinefit holds it: its default value.
            const Coordinate& coord = model.coordinates()[static_cast<std::size_t>(j.velocity_coordinates[c])];
            mobods[k].setOneQ(state, static_cast<int>(c), coord.locked ? coord.default_value : s.q[coord.q_index]);
          }
      }
    }
    assembler->setInternalState(state);  // converts to Euler angles, as the Assembler works
    first_frame = true;
  }

  // Simbody → kinefit, the inverse of Reset.
  void SolvedState(State& s) const {
    const SimTK::State& solved = assembler->getInternalState();
    for (std::size_t k = 0; k < mobods.size(); ++k) {
      const int ji = JointOf(k);
      const Joint& j = model.joint(ji);
      const Pose X = ToPose(mobods[k].getMobilizerTransform(solved));
      switch (kinds[k]) {
        case Mobilizer::kWeld: break;
        case Mobilizer::kBall: JointRotation(s, ji) = X.R; break;
        case Mobilizer::kFree:
          JointRotation(s, ji) = X.R;
          for (int c = 0; c < 3; ++c)
            s.q[model.coordinates()[static_cast<std::size_t>(j.velocity_coordinates[static_cast<std::size_t>(c)])].q_index] = X.p(c);
          break;
        default:
          for (std::size_t c = 0; c < j.velocity_coordinates.size(); ++c) {
            const int qi = model.coordinates()[static_cast<std::size_t>(j.velocity_coordinates[c])].q_index;
            s.q[qi] = mobods[k].getOneQ(solved, static_cast<int>(c));
          }
      }
    }
  }

  SimTK::MobilizedBody MakeMobilizer(SimTK::MobilizedBody& parent, const Joint& j, const SimTK::Body& body,
                                     Mobilizer& kind) {
    Mat3 R = Mat3::Identity();
    kind = NativeMobilizer(j, R);
    // F on the parent = its joint frame, M on the child = its joint frame, both turned by
    // R so that Simbody's axes are the joint's: then R_FM = Rᵀ R_jointP_jointC R.
    const Pose R_pose{R, Vec3::Zero()};
    const SimTK::Transform X_PF = ToTransform(j.X_parent_jointP * R_pose), X_BM = ToTransform(j.X_child_jointC * R_pose);
    switch (kind) {
      case Mobilizer::kWeld: return SimTK::MobilizedBody::Weld(parent, X_PF, body, X_BM);
      case Mobilizer::kPin: return SimTK::MobilizedBody::Pin(parent, X_PF, body, X_BM);
      case Mobilizer::kSlider: return SimTK::MobilizedBody::Slider(parent, X_PF, body, X_BM);
      case Mobilizer::kUniversal: return SimTK::MobilizedBody::Universal(parent, X_PF, body, X_BM);
      case Mobilizer::kGimbal: return SimTK::MobilizedBody::Gimbal(parent, X_PF, body, X_BM);
      case Mobilizer::kBall: return SimTK::MobilizedBody::Ball(parent, X_PF, body, X_BM);
      case Mobilizer::kFree: return SimTK::MobilizedBody::Free(parent, X_PF, body, X_BM);
      case Mobilizer::kFunctionBased: break;
    }
    // The spatial transform itself: the same six axes and functions, each function's
    // arguments the mobilizer q of its coordinates (q k = independent coordinate k).
    std::vector<const SimTK::Function*> functions;
    std::vector<std::vector<int>> arguments;
    std::vector<SimTK::Vec3> axes;
    const std::array<Vec3, 6> axis = FunctionBasedAxes(j);
    for (std::size_t i = 0; i < 6; ++i) {
      const TransformAxis& t = j.transform[i];
      std::vector<int> args;
      for (int c : t.coordinates) {
        const auto it = std::find(j.velocity_coordinates.begin(), j.velocity_coordinates.end(), c);
        if (it == j.velocity_coordinates.end())
          throw std::runtime_error("SimbodyBaseline: joint '" + j.name + "' has an axis driven by a coordinate that is not its own");
        args.push_back(static_cast<int>(it - j.velocity_coordinates.begin()));
      }
      functions.push_back(new WrappedFunction(t.function, static_cast<int>(args.size())));  // the mobilizer owns it
      arguments.push_back(args);
      axes.push_back(ToSimTK(axis[i]));
    }
    return SimTK::MobilizedBody::FunctionBased(parent, X_PF, body, X_BM, static_cast<int>(j.velocity_coordinates.size()),
                                               functions, arguments, axes);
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
void SimbodyBaseline::SolvedState(State& state) const { impl_->SolvedState(state); }

SimbodyFrameReport SimbodyBaseline::Solve(double time_s, const std::vector<Sample>& samples,
                                          std::vector<Pose>& X_world_segment) {
  return impl_->Solve(time_s, samples, X_world_segment);
}

}  // namespace kinefit::bench
