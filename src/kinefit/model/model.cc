#include "kinefit/model/model.h"

#include <array>
#include <utility>

namespace kinefit {

namespace {
constexpr std::array<std::pair<JointType, std::string_view>, 9> kJointTypeNames{{
    {JointType::kWeld, "weld"},
    {JointType::kRevolute, "revolute"},
    {JointType::kPrismatic, "prismatic"},
    {JointType::kUniversal, "universal"},
    {JointType::kGimbal, "gimbal"},
    {JointType::kBall, "ball"},
    {JointType::kFree, "free"},
    {JointType::kPlanar, "planar"},
    {JointType::kCustom, "custom"},
}};

template <typename T>
int FindByName(const std::vector<T>& items, std::string_view name) {
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (items[i].name == name) return static_cast<int>(i);
  }
  return -1;
}
}  // namespace

std::string_view ToString(JointType t) {
  for (const auto& [type, name] : kJointTypeNames) {
    if (type == t) return name;
  }
  return "?";
}

std::optional<JointType> ParseJointType(std::string_view name) {
  for (const auto& [type, n] : kJointTypeNames) {
    if (n == name) return type;
  }
  return std::nullopt;
}

std::string_view ToString(CoordinateUnit u) { return u == CoordinateUnit::kMetre ? "m" : "rad"; }

int Model::FindSegment(std::string_view name) const { return FindByName(segments_, name); }
int Model::FindJoint(std::string_view name) const { return FindByName(joints_, name); }
int Model::FindSensor(std::string_view name) const { return FindByName(sensors_, name); }
int Model::FindCoordinate(std::string_view name) const { return FindByName(coordinates_, name); }

}  // namespace kinefit
