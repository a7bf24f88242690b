#include "kinefit/results/weights_file.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cmath>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/common/text.h"
#include "kinefit/common/yaml_errors.h"
#include "kinefit/math/units.h"

namespace kinefit {

RobustLoss ParseRobustLoss(const std::string& name) {
  if (name == "huber") return RobustLoss::kHuber;
  if (name == "cauchy") return RobustLoss::kCauchy;
  if (name == "none") return RobustLoss::kNone;
  throw InputError("unknown robust loss '" + name + "' (expected huber, cauchy or none)");
}

namespace {
void ApplyWeights(std::string_view text, const std::string& file, const Model& model, LmOptions& options) {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(text));
  } catch (const YAML::ParserException& e) {
    throw InputError::AtLine(file, e.mark.line + 1, "YAML syntax error: " + e.msg);
  }
  auto fail = [&](const YAML::Node& n, const std::string& msg) -> InputError {
    return InputError::AtLine(file, n.Mark().line + 1, msg);
  };
  // Physical ranges: a sigma of 1e-300 mm squares to 0 in the solver's weights.
  auto number = [&](const YAML::Node& n, const std::string& what, double lo, double hi) {
    const auto v = n.IsScalar() ? ParseDouble(n.as<std::string>()) : std::nullopt;
    if (!v || !std::isfinite(*v) || *v < lo || *v > hi) {
      throw fail(n, fmt::format("{} must be a number from {:g} to {:g}, got '{}'", what, lo, hi,
                                n.IsScalar() ? n.as<std::string>() : std::string("a list or mapping")));
    }
    return *v;
  };
  if (!root.IsMap()) throw InputError::InFile(file, "expected a mapping with default, robust and sensors");
  const std::size_t ns = model.sensors().size();
  std::vector<std::string> names;
  for (const Sensor& s : model.sensors()) names.push_back(s.name);
  auto sensor_index = [&](const YAML::Node& key) {
    const std::string name = key.as<std::string>();
    const int s = model.FindSensor(name);
    if (s < 0) {
      const auto close = CloseMatches(name, names);
      throw fail(key, "unknown sensor '" + name + "'" + (close.empty() ? "" : "; did you mean " + Join(close, " or ") + "?"));
    }
    return s;
  };
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (key != "default" && key != "robust" && key != "sensors") {
      throw fail(kv.first, "unknown key '" + key + "' (expected default, robust or sensors)");
    }
  }
  auto apply_sigmas = [&](const YAML::Node& n, double& pos, double& rot) {
    for (const auto& kv : n) {
      const std::string k = kv.first.as<std::string>();
      if (k == "position_sigma_mm") pos = number(kv.second, k, 1e-3, 1e4) * 1e-3;
      else if (k == "orientation_sigma_deg") rot = number(kv.second, k, 1e-3, 180.0) * kRadPerDeg;
      else throw fail(kv.first, "unknown key '" + k + "' (expected position_sigma_mm or orientation_sigma_deg)");
    }
  };
  if (const YAML::Node d = root["default"]) apply_sigmas(d, options.default_position_sigma_m, options.default_orientation_sigma_rad);
  if (const YAML::Node s = root["sensors"]) {
    if (!s.IsMap()) throw fail(s, "'sensors' must map sensor names to {position_sigma_mm, orientation_sigma_deg}");
    if (options.position_sigma_m.empty()) options.position_sigma_m.assign(ns, options.default_position_sigma_m);
    if (options.orientation_sigma_rad.empty()) options.orientation_sigma_rad.assign(ns, options.default_orientation_sigma_rad);
    for (const auto& kv : s) {
      const int i = sensor_index(kv.first);
      apply_sigmas(kv.second, options.position_sigma_m[i], options.orientation_sigma_rad[i]);
    }
  }
  if (const YAML::Node r = root["robust"]) {
    for (const auto& kv : r) {
      const std::string k = kv.first.as<std::string>();
      if (k == "loss") {
        try {
          options.robust_loss = ParseRobustLoss(kv.second.as<std::string>());
        } catch (const InputError& e) {
          throw fail(kv.second, e.what());
        }
      }
      else if (k == "scale_sigmas") options.robust_scale_sigmas = number(kv.second, k, 1e-2, 1e3);
      else if (k == "sensors") {
        options.robust_sensors.assign(ns, false);
        for (const auto& n : kv.second) options.robust_sensors[sensor_index(n)] = true;
      } else {
        throw fail(kv.first, "unknown key '" + k + "' (expected loss, scale_sigmas or sensors)");
      }
    }
  }
}
}  // namespace

void ApplyWeightsFile(const std::filesystem::path& path, const Model& model, LmOptions& options) {
  const std::string text = ReadFile(path, 16u << 20);
  ApplyWeightsYaml(text, path.string(), model, options);
}

void ApplyWeightsYaml(std::string_view text, const std::string& file, const Model& model, LmOptions& options) {
  WithYamlErrors(file, [&] { ApplyWeights(text, file, model, options); });
}

}  // namespace kinefit
