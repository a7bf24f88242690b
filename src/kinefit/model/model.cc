#include "kinefit/model/model.h"

namespace kinefit {

std::string_view ToString(JointType t) {
  switch (t) {
    case JointType::kBall: return "ball";
  }
  return "?";
}

namespace {
template <typename T>
int FindByName(const std::vector<T>& items, std::string_view name) {
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (items[i].name == name) return static_cast<int>(i);
  }
  return -1;
}
}  // namespace

int Model::FindSegment(std::string_view name) const { return FindByName(segments_, name); }
int Model::FindJoint(std::string_view name) const { return FindByName(joints_, name); }
int Model::FindSensor(std::string_view name) const { return FindByName(sensors_, name); }

}  // namespace kinefit
