// A dataset for `kinefit batch`: subjects, each with its calibration exercises and motion
// trials, read from a manifest (YAML) or from a folder laid out as docs/scale.md describes.
// Options stay as the single-trial commands spell them (`calibrate`'s and `ik`'s
// command-line options): the CLI parses them with the same definitions, and the exact
// text is part of what a finished trial's hash covers (resume).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace kinefit::batch {

struct TrialSource {
  std::string name;  // output folder name: the file or folder name without extension
  std::string data;  // measurements: a file or a `kinefit synth` folder
};

struct SubjectSource {
  std::string name;
  std::string model = "lower-limb", sensors, map;  // the generic model, as for `kinefit calibrate`
  std::vector<std::string> calibration;            // exercises; the first holds the reference posture
  std::vector<TrialSource> trials;
  std::vector<std::string> calibrate_options, ik_options;  // command-line words, e.g. {"--hinge-tolerance", "0.04"}
  std::string origin;  // where it was defined, for messages: "batch.yaml:12" or the subject folder
};

struct Dataset {
  std::filesystem::path source;  // the manifest or the folder
  std::vector<SubjectSource> subjects;
};

// Accepted file types for exercises and trials found in a folder.
bool IsMeasurementPath(const std::filesystem::path& path);

// A manifest file, or a folder (with an optional batch.yaml of defaults). Throws
// InputError "FILE:LINE: ..." for a bad manifest, naming the key and what was expected;
// every named file must exist; subject and trial names must be unique.
Dataset ReadDataset(const std::filesystem::path& manifest_or_folder);

}  // namespace kinefit::batch
