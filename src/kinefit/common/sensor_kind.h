// What a sensor measures (method.md §3): a marker position, an orientation, or both.
#pragma once

#include <optional>
#include <string_view>

namespace kinefit {

enum class SensorKind { kPosition, kOrientation, kCombined };

constexpr bool MeasuresPosition(SensorKind k) { return k != SensorKind::kOrientation; }
constexpr bool MeasuresOrientation(SensorKind k) { return k != SensorKind::kPosition; }

constexpr std::string_view ToString(SensorKind k) {
  switch (k) {
    case SensorKind::kPosition: return "position";
    case SensorKind::kOrientation: return "orientation";
    case SensorKind::kCombined: return "combined";
  }
  return "?";
}

constexpr std::optional<SensorKind> ParseSensorKind(std::string_view s) {
  if (s == "position") return SensorKind::kPosition;
  if (s == "orientation") return SensorKind::kOrientation;
  if (s == "combined") return SensorKind::kCombined;
  return std::nullopt;
}

}  // namespace kinefit
