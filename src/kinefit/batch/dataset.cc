#include "kinefit/batch/dataset.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <set>
#include <sstream>

#include "kinefit/common/error.h"
#include "kinefit/common/file_id.h"
#include "kinefit/common/files.h"
#include "kinefit/common/yaml_errors.h"

namespace kinefit::batch {

namespace fs = std::filesystem;

namespace {

constexpr const char* kDefaultsName = "batch.yaml";

struct Ctx {
  std::string file;
  fs::path root;  // relative paths start here
  [[noreturn]] void Fail(const YAML::Node& n, const std::string& message) const {
    if (n.Mark().is_null()) throw InputError::InFile(file, message);
    throw InputError::AtLine(file, n.Mark().line + 1, message);
  }
  std::string Where(const YAML::Node& n) const { return file + ":" + std::to_string(n.Mark().line + 1); }
};

void CheckKeys(const Ctx& ctx, const YAML::Node& map, const std::set<std::string>& allowed, const std::string& what) {
  for (const auto& kv : map) {
    const std::string key = kv.first.as<std::string>();
    if (!allowed.count(key)) {
      std::string list;
      for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
      ctx.Fail(kv.first, "unknown key '" + key + "' in " + what + " (expected one of: " + list + ")");
    }
  }
}

std::string Scalar(const Ctx& ctx, const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar()) ctx.Fail(n, "'" + key + "' takes a single name or path, e.g. " + key + ": NAME");
  return n.as<std::string>();
}

// "--a 1 --b x" or [--a, 1, --b, x]: the words of a command line.
std::vector<std::string> Words(const Ctx& ctx, const YAML::Node& n, const std::string& key) {
  std::vector<std::string> words;
  if (n.IsScalar()) {
    std::istringstream in(n.as<std::string>());
    for (std::string w; in >> w;) words.push_back(w);
  } else if (n.IsSequence()) {
    for (const auto& w : n) words.push_back(Scalar(ctx, w, key));
  } else {
    ctx.Fail(n, "'" + key + "' takes the options of `kinefit " + key + "` as one string or a list of words, e.g. " + key +
                    ": --lowpass 6");
  }
  for (const std::string& w : words) {
    for (const char* refused : {"-o", "--out", "--data", "--model", "--sensors", "--map", "--json", "--setup"}) {
      if (w == refused) {
        ctx.Fail(n, "'" + key + "' cannot set " + w + ": the batch sets it (model, sensors and map are keys of their own)");
      }
    }
  }
  return words;
}

std::string Resolve(const Ctx& ctx, const YAML::Node& n, const std::string& key) {
  const std::string text = Scalar(ctx, n, key);
  const fs::path p = fs::path(text).is_absolute() ? fs::path(text) : ctx.root / text;
  std::error_code ec;
  if (!fs::exists(p, ec)) ctx.Fail(n, "'" + key + "': no such file or folder: " + p.string() + " (paths are relative to " + ctx.root.string() + ")");
  return p.lexically_normal().string();
}

std::vector<std::string> Paths(const Ctx& ctx, const YAML::Node& n, const std::string& key) {
  std::vector<std::string> out;
  if (n.IsScalar()) {
    out.push_back(Resolve(ctx, n, key));
  } else if (n.IsSequence()) {
    for (const auto& p : n) out.push_back(Resolve(ctx, p, key));
  } else {
    ctx.Fail(n, "'" + key + "' takes a list of files or folders, e.g. " + key + ": [static.trc, walk1.trc]");
  }
  return out;
}

std::string TrialName(const std::string& path) { return fs::path(LastName(path)).stem().string(); }

// The keys a subject shares with the defaults.
void ReadCommon(const Ctx& ctx, const YAML::Node& map, SubjectSource* s) {
  if (map["model"]) {  // a built-in name or a file
    const std::string m = Scalar(ctx, map["model"], "model");
    const fs::path p = ctx.root / m;
    std::error_code ec;
    s->model = fs::path(m).is_absolute() || !fs::exists(p, ec) ? m : p.lexically_normal().string();
  }
  if (map["sensors"]) {
    const std::string m = Scalar(ctx, map["sensors"], "sensors");
    std::error_code ec;
    s->sensors = fs::path(m).is_absolute() || !fs::exists(ctx.root / m, ec) ? m : (ctx.root / m).lexically_normal().string();
  }
  if (map["map"]) {
    const std::string m = Scalar(ctx, map["map"], "map");
    std::error_code ec;
    s->map = fs::path(m).is_absolute() || !fs::exists(ctx.root / m, ec) ? m : (ctx.root / m).lexically_normal().string();
  }
  if (map["calibrate"]) s->calibrate_options = Words(ctx, map["calibrate"], "calibrate");
  if (map["ik"]) s->ik_options = Words(ctx, map["ik"], "ik");
}

SubjectSource ReadSubject(const Ctx& ctx, const YAML::Node& n, const SubjectSource& defaults) {
  if (!n.IsMap()) ctx.Fail(n, "each entry of 'subjects' is a mapping: {name: S1, calibration: [...], trials: [...]}");
  CheckKeys(ctx, n, {"name", "model", "sensors", "map", "calibrate", "ik", "calibration", "trials"}, "a subject");
  SubjectSource s = defaults;
  s.origin = ctx.Where(n);
  if (!n["name"]) ctx.Fail(n, "a subject needs 'name' (its output folder)");
  s.name = Scalar(ctx, n["name"], "name");
  if (s.name.empty() || s.name.find('/') != std::string::npos || s.name[0] == '.') {
    ctx.Fail(n["name"], "subject name '" + s.name + "' cannot be an output folder name (not empty, no '/', no leading '.')");
  }
  ReadCommon(ctx, n, &s);
  if (!n["calibration"]) ctx.Fail(n, "subject '" + s.name + "' needs 'calibration': its calibration exercises, the static trial first");
  s.calibration = Paths(ctx, n["calibration"], "calibration");
  if (!n["trials"]) ctx.Fail(n, "subject '" + s.name + "' needs 'trials': the motion trials to track");
  const YAML::Node trials = n["trials"];
  if (!trials.IsSequence()) ctx.Fail(trials, "'trials' takes a list: paths, or {name: N, data: PATH} entries");
  std::set<std::string> names;
  for (const auto& t : trials) {
    TrialSource trial;
    if (t.IsMap()) {
      CheckKeys(ctx, t, {"name", "data"}, "a trial");
      if (!t["data"]) ctx.Fail(t, "a trial entry needs 'data' (its measurements)");
      trial.data = Resolve(ctx, t["data"], "data");
      trial.name = t["name"] ? Scalar(ctx, t["name"], "name") : TrialName(trial.data);
    } else {
      trial.data = Resolve(ctx, t, "trials");
      trial.name = TrialName(trial.data);
    }
    if (trial.name.empty() || trial.name == "calibration" || trial.name.find('/') != std::string::npos || trial.name[0] == '.') {
      ctx.Fail(t, "trial name '" + trial.name + "' cannot be an output folder name (not empty, no '/', not 'calibration', no leading '.')");
    }
    if (!names.insert(trial.name).second) {
      ctx.Fail(t, "subject '" + s.name + "' has two trials named '" + trial.name + "'; their outputs would overwrite each other "
                  "(give one a name: {name: walk1b, data: ...})");
    }
    s.trials.push_back(trial);
  }
  return s;
}

Dataset ReadManifest(const fs::path& path) {
  const std::string file = path.string();
  const std::string text = ReadFile(path, std::size_t(64) << 20);
  return WithYamlErrors(file, [&] {
    YAML::Node root;
    try {
      root = YAML::Load(text);
    } catch (const YAML::ParserException& e) {
      throw InputError::AtLine(file, e.mark.line + 1, "not valid YAML: " + e.msg);
    }
    Ctx ctx{file, path.parent_path().empty() ? fs::path(".") : path.parent_path()};
    if (!root.IsMap()) ctx.Fail(root, "a batch manifest is a mapping with 'subjects' (docs/scale.md)");
    CheckKeys(ctx, root, {"root", "model", "sensors", "map", "calibrate", "ik", "subjects"}, "the manifest");
    if (root["root"]) ctx.root = ctx.root / Scalar(ctx, root["root"], "root");
    SubjectSource defaults;
    ReadCommon(ctx, root, &defaults);
    Dataset d{path, {}};
    const YAML::Node subjects = root["subjects"];
    if (!subjects || !subjects.IsSequence() || subjects.size() == 0) {
      ctx.Fail(subjects ? subjects : root, "the manifest needs 'subjects': a list of {name, calibration, trials}");
    }
    std::set<std::string> names;
    for (const auto& n : subjects) {
      d.subjects.push_back(ReadSubject(ctx, n, defaults));
      if (!names.insert(d.subjects.back().name).second) ctx.Fail(n, "two subjects are named '" + d.subjects.back().name + "'");
    }
    return d;
  });
}

std::vector<fs::path> Entries(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().filename().string()[0] != '.' && IsMeasurementPath(e.path())) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

SubjectSource ScanSubject(const fs::path& dir, const SubjectSource& defaults) {
  SubjectSource s = defaults;
  s.name = dir.filename().string();
  s.origin = dir.string();
  for (const fs::path& p : Entries(dir)) {
    if (p.filename().string().starts_with("static")) s.calibration.push_back(p.string());
  }
  if (s.calibration.size() > 1) {
    throw InputError::InFile(dir.string(), "more than one static trial (static*): keep one, the reference posture");
  }
  for (const fs::path& p : Entries(dir / "calibration")) s.calibration.push_back(p.string());
  for (const fs::path& p : Entries(dir / "trials")) s.trials.push_back({TrialName(p.string()), p.string()});
  if (s.calibration.empty()) {
    throw InputError::InFile(dir.string(), "subject folder without calibration exercises: expected static.<ext> and/or "
                                           "calibration/<exercise> (.c3d, .trc, .sto, .tsv or a `kinefit synth` folder)");
  }
  if (s.trials.empty()) throw InputError::InFile(dir.string(), "subject folder without trials: expected trials/<trial> files");
  std::set<std::string> names;
  for (const TrialSource& t : s.trials) {
    if (!names.insert(t.name).second) {
      throw InputError::InFile((dir / "trials").string(), "two trials are named '" + t.name + "' (e.g. walk.trc and walk.c3d): rename one");
    }
  }
  return s;
}

Dataset ScanFolder(const fs::path& dir) {
  SubjectSource defaults;
  const fs::path defaults_file = dir / kDefaultsName;
  std::error_code ec;
  if (fs::exists(defaults_file, ec)) {
    const std::string file = defaults_file.string();
    const std::string text = ReadFile(defaults_file, std::size_t(1) << 20);
    WithYamlErrors(file, [&] {
      YAML::Node root;
      try {
        root = YAML::Load(text);
      } catch (const YAML::ParserException& e) {
        throw InputError::AtLine(file, e.mark.line + 1, "not valid YAML: " + e.msg);
      }
      const Ctx ctx{file, dir};
      if (root.IsNull()) return 0;
      if (!root.IsMap()) ctx.Fail(root, "batch.yaml holds the defaults of every subject: model, sensors, map, calibrate, ik");
      CheckKeys(ctx, root, {"model", "sensors", "map", "calibrate", "ik"}, "a folder's batch.yaml (subjects are its folders)");
      ReadCommon(ctx, root, &defaults);
      return 0;
    });
  }
  Dataset d{dir, {}};
  std::vector<fs::path> subjects;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_directory() && e.path().filename().string()[0] != '.') subjects.push_back(e.path());
  }
  std::sort(subjects.begin(), subjects.end());
  for (const fs::path& s : subjects) d.subjects.push_back(ScanSubject(s, defaults));
  if (d.subjects.empty()) {
    throw InputError::InFile(dir.string(), "no subject folders: expected DIR/<subject>/{static.<ext>, calibration/, trials/} "
                                           "(docs/scale.md), or give a manifest file");
  }
  return d;
}

}  // namespace

bool IsMeasurementPath(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return fs::exists(path / "measurements.tsv", ec);
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".c3d" || ext == ".trc" || ext == ".sto" || ext == ".tsv";
}

Dataset ReadDataset(const fs::path& source) {
  std::error_code ec;
  if (!fs::exists(source, ec)) throw InputError::InFile(source.string(), "no such manifest or folder");
  return fs::is_directory(source, ec) ? ScanFolder(source) : ReadManifest(source);
}

}  // namespace kinefit::batch
