// `kinefit batch` as a user runs it, on a synthetic dataset of 2 subjects × 2 trials
// (virtual subjects recorded by `kinefit synth`): the same results as `kinefit calibrate`
// + `kinefit ik` trial by trial, the true joint angles recovered, resume, a broken trial
// reported while the others finish, and bad manifests named by file and line.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>
#include <unistd.h>

#include "kinefit/batch/dataset.h"
#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "run_kinefit.h"

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

using Result = kinefit::testing::RunResult;

Result Kinefit(const std::string& args) { return kinefit::testing::RunKinefit(args); }

fs::path Temp(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("kinefit_batch_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// DIR/<S1,S2>/{calibration/{calib-hips,calib-knees,calib-ankles}, trials/{sit-down,walk}}.
void Synth(const fs::path& dir, const std::string& motion, int seed, const std::string& noise_mm) {
  const Result r = Kinefit("synth --model virtual-subject --motion " + motion + " --rate 50 --noise-mm " + noise_mm +
                           " --seed " + std::to_string(seed) + " -o " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
}

// One per process: ctest runs each test in its own process, several at once.
const fs::path& Dataset() {
  static const fs::path dir = [] {
    const fs::path d = Temp("dataset_" + std::to_string(::getpid()));
    int seed = 1;
    for (const char* subject : {"S1", "S2"}) {
      const std::string noise = "1";  // the seeds differ per recording
      for (const char* m : {"calib-hips", "calib-knees", "calib-ankles"}) Synth(d / subject / "calibration" / m, m, seed++, noise);
      for (const char* m : {"sit-down", "walk"}) Synth(d / subject / "trials" / m, m, seed++, noise);
    }
    kinefit::WriteFileAtomic(d / "batch.yaml", "model: lower-limb\nsensors: v3-clusters\n");
    return d;
  }();
  static const struct RemoveAtExit {
    ~RemoveAtExit() { std::error_code ec; fs::remove_all(dir, ec); }
  } remove_at_exit;
  return dir;
}

// The CSV as rows of fields (no quoted commas in what these tests read).
std::vector<std::vector<std::string>> Csv(const fs::path& file) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(kinefit::ReadFile(file));
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> fields;
    std::istringstream l(line);
    for (std::string f; std::getline(l, f, ',');) fields.push_back(f);
    rows.push_back(fields);
  }
  return rows;
}

int Column(const std::vector<std::vector<std::string>>& csv, const std::string& name) {
  const auto& h = csv.at(0);
  const auto it = std::find(h.begin(), h.end(), name);
  EXPECT_NE(it, h.end()) << name;
  return static_cast<int>(it - h.begin());
}

// frames.csv without its solve_us column (a time measurement, different every run) and
// its provenance line (it names the run).
std::string WithoutSolveTimes(const fs::path& file) {
  std::istringstream in(kinefit::ReadFile(file));
  std::string out;
  for (std::string line; std::getline(in, line);) {
    if (line.starts_with("#")) continue;
    std::istringstream l(line);
    int k = 0;
    for (std::string f; std::getline(l, f, ','); ++k) {
      if (k != 8) out += f + ",";
    }
    out += "\n";
  }
  return out;
}

// A model file or CSV without its comment lines (they name the command that wrote it).
std::string WithoutComments(const fs::path& file) {
  std::istringstream in(kinefit::ReadFile(file));
  std::string out;
  for (std::string line; std::getline(in, line);) {
    if (!line.starts_with("#")) out += line + "\n";
  }
  return out;
}

// A .mot without its header lines that name the run (run id, command line, provenance).
std::string MotBody(const fs::path& file) {
  std::istringstream in(kinefit::ReadFile(file));
  std::string out, line;
  bool header = true;
  while (std::getline(in, line)) {
    if (header) header = line != "endheader";
    else out += line + "\n";
  }
  return out;
}

TEST(Batch, FolderEqualsCalibrateAndIkTrialByTrial) {
  const fs::path out = Temp("folder") / "out";
  const Result r = Kinefit("batch " + Dataset().string() + " -o " + out.string() + " --jobs 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("4 trial(s): 4 ok, 0 flagged, 0 failed"));
  const auto csv = Csv(out / "summary.csv");
  ASSERT_EQ(csv.size(), 5u);
  const int status = Column(csv, "status"), frames = Column(csv, "frames"), rms = Column(csv, "marker_rms_mm"),
            calibration = Column(csv, "calibration"), report = Column(csv, "report");
  const std::string index = kinefit::ReadFile(out / "index.html");
  for (std::size_t k = 1; k < csv.size(); ++k) {
    EXPECT_EQ(csv[k][status], "ok");
    EXPECT_GT(std::stoi(csv[k][frames]), 100);
    // Markers with 1 mm noise per axis: per-frame RMS of the 3-D error below 3 mm.
    EXPECT_GT(std::stod(csv[k][rms]), 0.3);
    EXPECT_LT(std::stod(csv[k][rms]), 3.0);
    EXPECT_THAT(csv[k][calibration], HasSubstr("LHip ok"));
    EXPECT_THAT(index, HasSubstr("href=\"" + csv[k][report] + "\""));
    EXPECT_TRUE(fs::exists(out / csv[k][report])) << csv[k][report];
  }
  // Each trial as the single-trial commands give it.
  for (const char* subject : {"S1", "S2"}) {
    const fs::path d = Dataset() / subject, single = Temp(std::string("single_") + subject);
    const std::string c = d.string() + "/calibration/";
    // A folder's exercises go in name order (docs/scale.md).
    Result s = Kinefit("calibrate --model lower-limb --sensors v3-clusters --data " + c + "calib-ankles " + c + "calib-hips " + c +
                       "calib-knees -o " + (single / (std::string(subject) + ".yaml")).string());
    ASSERT_EQ(s.exit_code, 0) << s.output;
    EXPECT_EQ(WithoutComments(out / subject / "calibration" / "subject.yaml"), WithoutComments(single / (std::string(subject) + ".yaml")));
    for (const char* trial : {"sit-down", "walk"}) {
      s = Kinefit("ik --no-report --model " + (single / (std::string(subject) + ".yaml")).string() + " --data " +
                  (d / "trials" / trial).string() + " -o " + (single / trial).string());
      ASSERT_EQ(s.exit_code, 0) << s.output;
      for (const char* f : {"joint_angles.mot", "frames.csv", "sensor_errors.csv", "segment_poses.csv"}) {
        const fs::path batch_file = out / subject / trial / f, single_file = single / trial / f;
        auto read = [&](const fs::path& file) {
          if (file.extension() == ".mot") return MotBody(file);
          return file.filename() == "frames.csv" ? WithoutSolveTimes(file) : WithoutComments(file);  // CSVs: the provenance line
        };
        const std::string a = read(batch_file), b = read(single_file);
        EXPECT_FALSE(a.empty()) << batch_file;
        EXPECT_TRUE(a == b) << subject << "/" << trial << "/" << f << " differs from the single-trial commands' output";
      }
      // Against the virtual subject's truth (truth.mot beside the data): joint angles within 3°.
      const nlohmann::json summary = nlohmann::json::parse(kinefit::ReadFile(out / subject / trial / "summary.json"));
      ASSERT_TRUE(summary.contains("joints")) << "no comparison with truth.mot";
      for (const auto& [joint, e] : summary["joints"].items()) {
        EXPECT_LT(e["angle_error_rms_deg"].get<double>(), 3.0) << subject << "/" << trial << " " << joint;
      }
    }
  }
}

TEST(Batch, ResumeSkipsFinishedTrialsAndRedoesChangedOnes) {
  const fs::path root = Temp("resume"), data = root / "data", out = root / "out";
  fs::copy(Dataset(), data, fs::copy_options::recursive);
  Result r = Kinefit("batch " + data.string() + " -o " + out.string() + " --no-report");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string first = kinefit::ReadFile(out / "S2" / "walk" / "joint_angles.mot");
  r = Kinefit("batch " + data.string() + " -o " + out.string() + " --no-report");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("4 finished earlier and skipped"));
  EXPECT_EQ(kinefit::ReadFile(out / "S2" / "walk" / "joint_angles.mot"), first);  // not rewritten: same run id inside
  auto csv = Csv(out / "summary.csv");
  for (std::size_t k = 1; k < csv.size(); ++k) EXPECT_EQ(csv[k][Column(csv, "resumed")], "yes");
  // One trial's data change: only that trial runs again.
  const fs::path tsv = data / "S1" / "trials" / "walk" / "measurements.tsv";
  std::string text = kinefit::ReadFile(tsv);
  text += "\n";  // same measurements, different content hash
  kinefit::WriteFileAtomic(tsv, text);
  r = Kinefit("batch " + data.string() + " -o " + out.string() + " --no-report");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("3 finished earlier and skipped"));
  csv = Csv(out / "summary.csv");
  for (std::size_t k = 1; k < csv.size(); ++k) {
    const bool changed = csv[k][0] == "S1" && csv[k][1] == "walk";
    EXPECT_EQ(csv[k][Column(csv, "resumed")], changed ? "no" : "yes") << csv[k][0] << "/" << csv[k][1];
  }
  // Different options: every trial again.
  kinefit::WriteFileAtomic(data / "batch.yaml", "model: lower-limb\nsensors: v3-clusters\nik: --smooth 0.5\n");
  r = Kinefit("batch " + data.string() + " -o " + out.string() + " --no-report");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("0 finished earlier and skipped"));
}

TEST(Batch, BrokenTrialIsReportedAndTheOthersFinish) {
  const fs::path root = Temp("broken"), out = root / "out";
  const fs::path broken = root / "broken.trc";
  kinefit::WriteFileAtomic(broken, "this is not a TRC file\n");
  const fs::path s1 = Dataset() / "S1";
  const std::string manifest =
      "model: lower-limb\nsensors: v3-clusters\nsubjects:\n"
      "  - name: S1\n"
      "    calibration: [" + (s1 / "calibration/calib-hips").string() + ", " + (s1 / "calibration/calib-knees").string() + ", " +
      (s1 / "calibration/calib-ankles").string() + "]\n"
      "    trials: [" + (s1 / "trials/sit-down").string() + ", broken.trc]\n";
  kinefit::WriteFileAtomic(root / "m.yaml", manifest);
  const Result r = Kinefit("batch " + (root / "m.yaml").string() + " -o " + out.string() + " --no-report -j 2");
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_THAT(r.output, HasSubstr("failed: S1/broken: "));
  EXPECT_THAT(r.output, HasSubstr("broken.trc"));
  const auto csv = Csv(out / "summary.csv");
  ASSERT_EQ(csv.size(), 3u);
  EXPECT_EQ(csv[1][1], "sit-down");
  EXPECT_EQ(csv[1][Column(csv, "status")], "ok");
  EXPECT_EQ(csv[2][Column(csv, "status")], "failed");
  EXPECT_TRUE(fs::exists(out / "S1" / "sit-down" / "joint_angles.mot"));
  EXPECT_FALSE(fs::exists(out / "S1" / "broken"));  // nothing half-written
}

// ReadDataset's message for a manifest, which must name the file and line.
std::string ManifestError(const std::string& text) {
  const fs::path root = Temp("manifest");
  kinefit::WriteFileAtomic(root / "a.trc", "x");
  kinefit::WriteFileAtomic(root / "m.yaml", text);
  try {
    kinefit::batch::ReadDataset(root / "m.yaml");
  } catch (const kinefit::InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(Batch, BadManifestsNameFileAndLine) {
  EXPECT_THAT(ManifestError("model: lower-limb\nsubject:\n  - name: S1\n"), HasSubstr("m.yaml:2: unknown key 'subject'"));
  EXPECT_THAT(ManifestError("subjects:\n  - name: S1\n    calibration: [a.trc, missing.trc]\n    trials: [a.trc]\n"),
              HasSubstr("m.yaml:3: 'calibration': no such file or folder"));
  EXPECT_THAT(ManifestError("subjects:\n  - name: S1\n    trials: [a.trc]\n"), HasSubstr("m.yaml:2: subject 'S1' needs 'calibration'"));
  EXPECT_THAT(ManifestError("subjects:\n  - {name: S1, calibration: [a.trc], trials: [a.trc, a.trc]}\n"),
              HasSubstr("m.yaml:2: subject 'S1' has two trials named 'a'"));
  EXPECT_THAT(ManifestError("subjects: [\n"), HasSubstr("m.yaml:2: not valid YAML"));
  EXPECT_THAT(ManifestError("subjects:\n  - {calibration: [a.trc], trials: [a.trc],\n     name: ../up}\n"),
              HasSubstr("m.yaml:3: subject name '../up' cannot be an output folder name"));
  EXPECT_THAT(ManifestError("ik: -o x\nsubjects:\n  - {name: S1, calibration: [a.trc], trials: [a.trc]}\n"),
              HasSubstr("m.yaml:1: 'ik' cannot set -o"));
}

TEST(Batch, BadSubjectOptionNamesTheManifestLine) {
  const fs::path root = Temp("badoption");
  kinefit::WriteFileAtomic(root / "a.trc", "x");
  kinefit::WriteFileAtomic(root / "m.yaml", "subjects:\n  - name: S1\n    calibration: [a.trc]\n    trials: [a.trc]\n"
                                            "    ik: --smooth lots\n");
  const Result r = Kinefit("batch " + (root / "m.yaml").string() + " -o " + (root / "out").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("m.yaml:2: ik options: "));
  EXPECT_THAT(r.output, HasSubstr("--smooth"));
  EXPECT_FALSE(fs::exists(root / "out"));
}

TEST(Batch, FolderWithoutCalibrationIsRefused) {
  const fs::path root = Temp("nocal");
  fs::create_directories(root / "S1" / "trials");
  kinefit::WriteFileAtomic(root / "S1" / "trials" / "walk.trc", "x");
  const Result r = Kinefit("batch " + root.string() + " -o " + (root / "..").string() + "/kinefit_batch_nocal_out");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("S1: subject folder without calibration exercises"));
}

}  // namespace
