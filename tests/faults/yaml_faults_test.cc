// Grammar-based type confusion for every YAML input (model, sensor-set, sensor-map and
// weights files): each node of a real file in turn is replaced by a value of another
// kind (a list, a mapping, a word, an absurd or non-finite number, nothing), and the
// parser must either accept the file or throw InputError naming it — never another
// exception ("internal error ... bad conversion"), never a crash. Deterministic and
// bounded: at most kMaxMutations files per input.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "faults/fault_util.h"
#include "kinefit/common/error.h"
#include "kinefit/results/weights_file.h"
#include "kinefit/model/model_file.h"
#include "kinefit/motion/sensor_map.h"

namespace kinefit::faults {
namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr std::size_t kMaxMutations = 100;  // the sanitizer build: the same grammar, sparser (CI time)
#else
constexpr std::size_t kMaxMutations = 300;
#endif

const std::vector<std::string> kReplacements = {"[1, 2]", "{a: 1}", "banana", "1e400", "nan", "-1e300", "~", "[]", "\"a,b\""};

void CollectNodes(YAML::Node n, std::vector<YAML::Node>& out) {
  out.push_back(n);
  if (n.IsSequence()) {
    for (auto child : n) CollectNodes(child, out);
  } else if (n.IsMap()) {
    for (auto kv : n) {
      out.push_back(kv.first);
      CollectNodes(kv.second, out);
    }
  }
}

// Runs `parse` on every mutation of `text`; returns how many were tried.
std::size_t Mutate(const std::string& text, const std::string& file, const std::function<void(const std::string&)>& parse) {
  std::vector<YAML::Node> nodes;
  CollectNodes(YAML::Load(text), nodes);
  const std::size_t total = nodes.size() * kReplacements.size();
  const std::size_t stride = std::max<std::size_t>(1, total / kMaxMutations);
  std::size_t tried = 0;
  for (std::size_t m = 0; m < total; m += stride) {
    std::vector<YAML::Node> fresh;
    YAML::Node root = YAML::Load(text);
    CollectNodes(root, fresh);
    fresh[m / kReplacements.size()] = YAML::Load(kReplacements[m % kReplacements.size()]);
    YAML::Emitter e;
    e << root;
    const std::string mutated = e.c_str();
    try {
      parse(mutated);
    } catch (const InputError& err) {
      EXPECT_EQ(std::string(err.what()).rfind(file, 0), 0u) << "the message names the file:\n" << err.what() << "\n" << mutated;
    } catch (const std::exception& err) {
      ADD_FAILURE() << "not an InputError: " << err.what() << "\n--- input:\n" << mutated;
    }
    ++tried;
  }
  return tried;
}

std::string Source(const std::string& relative) { return Slurp(fs::path(KINEFIT_SOURCE_DIR) / relative); }

TEST(YamlFaults, TypeConfusionInModelFiles) {
  for (const std::string name : {"lower-limb", "full-body"}) {
    const std::string file = name + ".yaml";
    EXPECT_GE(Mutate(Source("data/models/" + file), file, [&](const std::string& t) { BuildModel(ParseModelYaml(t, file)); }), 50u);
  }
}

TEST(YamlFaults, TypeConfusionInSensorSetFiles) {
  for (const std::string name : {"v1-markers", "v2-combined"}) {
    const std::string file = name + ".yaml";
    EXPECT_GE(Mutate(Source("data/sensors/" + file), file, [&](const std::string& t) { ParseSensorSetYaml(t, file); }), 50u);
  }
}

TEST(YamlFaults, TypeConfusionInSensorMaps) {
  for (const std::string name : {"plugin-gait", "gait2354-clusters", "opensense"}) {
    const std::string file = name + ".yaml";
    EXPECT_GE(Mutate(Source("data/sensor-maps/" + file), file, [&](const std::string& t) { ParseSensorMap(t, file); }), 50u);
  }
}

TEST(YamlFaults, TypeConfusionInWeightsFiles) {
  const Model model = LoadModel("lower-limb", "v1-markers");
  const fs::path path = fs::temp_directory_path() / ("kinefit_faults_weights_" + std::to_string(getpid()) + ".yaml");
  const std::string weights =
      "default: {position_sigma_mm: 1, orientation_sigma_deg: 1}\n"
      "robust: {loss: huber, scale_sigmas: 10, sensors: [LFoot1, LFoot2]}\n"
      "sensors:\n  LFoot2: {position_sigma_mm: 5}\n  Pelvis1: {position_sigma_mm: 2, orientation_sigma_deg: 3}\n";
  EXPECT_GE(Mutate(weights, path.string(),
                   [&](const std::string& t) {
                     Spit(path, t);
                     LmOptions o;
                     ApplyWeightsFile(path, model, o);
                   }),
            40u);
  fs::remove(path);
}

TEST(YamlFaults, VersionKeysAreChecked) {
  try {
    ParseModelYaml("kinefit_model: banana\nsegments:\n  - {name: A}\n", "m.yaml");
    ADD_FAILURE() << "accepted version banana";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "m.yaml:1: unsupported model file version 'banana' (expected 1)");
  }
  try {
    ParseSensorSetYaml("kinefit_sensors: 2\nsensors: []\n", "s.yaml");
    ADD_FAILURE() << "accepted version 2";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "s.yaml:1: unsupported sensor-set file version '2' (expected 1)");
  }
}

TEST(YamlFaults, ListWhereANameBelongsGivesFileAndLine) {
  try {
    ParseModelYaml("kinefit_model: 1\nname: [1, 2]\nsegments:\n  - {name: A}\n", "m.yaml");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("m.yaml:2: ", 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace kinefit::faults
