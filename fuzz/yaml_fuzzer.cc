// libFuzzer target for kinefit's YAML inputs: the first byte chooses the kind of file
// (m: model, s: sensor set, p: sensor map, w: weights; anything else cycles through
// them), the rest is its text. Each parser must accept the text or throw InputError —
// never another exception (a yaml-cpp conversion error would reach the user as "internal
// error"), never a crash; a model it accepts must build or be refused with InputError,
// and a sensor set must go onto the lower-limb model the same way.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_check.h"
#include "kinefit/common/error.h"
#include "kinefit/results/weights_file.h"
#include "kinefit/model/model_file.h"
#include "kinefit/model/model_spec.h"
#include "kinefit/motion/sensor_map.h"

namespace {

const kinefit::Model& Target() {
  static const kinefit::Model model = kinefit::LoadModel("lower-limb", "v1-markers");
  return model;
}

void Parse(char kind, const std::string& text) {
  using namespace kinefit;
  switch (kind) {
    case 'm': {
      const Model m = BuildModel(ParseModelYaml(text, "fuzz.yaml"));
      KINEFIT_FUZZ_CHECK(!m.segments().empty());
      break;
    }
    case 's': {
      const Model m = WithSensors(Target(), ParseSensorSetYaml(text, "fuzz.yaml"));
      KINEFIT_FUZZ_CHECK(m.segments().size() == Target().segments().size());
      break;
    }
    case 'p':
      ParseSensorMap(text, "fuzz.yaml");
      break;
    default: {
      LmOptions o;
      ApplyWeightsYaml(text, "fuzz.yaml", Target(), o);
      break;
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  static constexpr char kKinds[] = {'m', 's', 'p', 'w'};
  char kind = static_cast<char>(data[0]);
  if (kind != 'm' && kind != 's' && kind != 'p' && kind != 'w') kind = kKinds[data[0] % 4];
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    Parse(kind, text);
  } catch (const kinefit::InputError&) {
  }
  // Anything else escapes, and libFuzzer reports the uncaught exception as a crash.
  return 0;
}
