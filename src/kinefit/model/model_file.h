// Model and sensor-set files (YAML; format in docs/model-format.md) and the built-ins.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "kinefit/model/model_spec.h"

namespace kinefit {

// Parses a model file's text. `file` names it in error messages ("file:line: ...").
ModelSpec ParseModelYaml(std::string_view text, const std::string& file);
// Parses a sensor-set file's text: just its sensors.
std::vector<SensorSpec> ParseSensorSetYaml(std::string_view text, const std::string& file);

// `model`: a built-in name (see BuiltinModels) or a path to a model file.
// `sensors`: empty (the model file's own sensors), a built-in set name or a path.
Model LoadModel(const std::string& model, const std::string& sensors = "");
std::vector<SensorSpec> LoadSensorSet(const std::string& sensors);

std::vector<std::string> BuiltinModels();      // "lower-limb"
std::vector<std::string> BuiltinSensorSets();  // "v1-markers", "v2-combined", ...

// The model as a model file (sensors and locks included); parses back to the same model.
std::string ModelToYaml(const Model& model, std::string_view header_comment = "");

}  // namespace kinefit
