// The fault-injection suite's tools: run the kinefit binary as a child process (with
// resource limits, killed after N ms, or left running), and check the invariants of an
// output directory after whatever happened (docs/reliability.md).
#pragma once

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace kinefit::faults {

namespace fs = std::filesystem;

inline std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void Spit(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

struct ChildOptions {
  long kill_after_ms = -1;  // SIGKILL after this long (-1: never)
  rlim_t address_space_bytes = 0, file_size_bytes = 0;  // 0: no limit
  double timeout_s = 60.0;  // a hang is a failure, not a stuck suite
  fs::path cwd;             // empty: the test's
};

struct Child {
  pid_t pid = -1;
  fs::path log;
};

struct Outcome {
  bool exited = false, killed_by_us = false, timed_out = false;
  int code = -1, signal = 0;
  double seconds = 0.0;
  std::string output;  // stdout and stderr
};

inline fs::path KinefitBinary() { return fs::path(KINEFIT_BINARY_DIR) / "apps/kinefit/kinefit"; }

inline Child Start(const std::vector<std::string>& args, const fs::path& log, const ChildOptions& o = {}) {
  Child c{-1, log};
  c.pid = fork();
  if (c.pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    if (!o.cwd.empty() && chdir(o.cwd.c_str()) != 0) _exit(126);
    if (o.address_space_bytes) {
      const rlimit r{o.address_space_bytes, o.address_space_bytes};
      setrlimit(RLIMIT_AS, &r);
    }
    if (o.file_size_bytes) {
      const rlimit r{o.file_size_bytes, o.file_size_bytes};
      setrlimit(RLIMIT_FSIZE, &r);
    }
    std::vector<std::string> all{KinefitBinary().string()};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return c;
}

inline Outcome Wait(const Child& c, const ChildOptions& o = {}) {
  Outcome r;
  const auto t0 = std::chrono::steady_clock::now();
  int status = 0;
  while (true) {
    const pid_t w = waitpid(c.pid, &status, WNOHANG);
    if (w == c.pid) break;
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (o.kill_after_ms >= 0 && ms >= o.kill_after_ms && !r.killed_by_us) {
      kill(c.pid, SIGKILL);
      r.killed_by_us = true;
    }
    if (ms > o.timeout_s * 1e3 && !r.timed_out) {
      kill(c.pid, SIGKILL);
      r.timed_out = true;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.exited = WIFEXITED(status);
  r.code = r.exited ? WEXITSTATUS(status) : -1;
  r.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  r.output = Slurp(c.log);
  return r;
}

inline Outcome RunKinefit(const std::vector<std::string>& args, const fs::path& log, const ChildOptions& o = {}) {
  return Wait(Start(args, log, o), o);
}

// A run that ended on its own: never a signal (SIGABRT, SIGSEGV), never a hang.
#define EXPECT_EXIT_CODE(outcome, expected)                                                  \
  do {                                                                                       \
    EXPECT_FALSE((outcome).timed_out) << (outcome).output;                                   \
    EXPECT_TRUE((outcome).exited) << "signal " << (outcome).signal << "\n" << (outcome).output; \
    EXPECT_EQ((outcome).code, (expected)) << (outcome).output;                               \
  } while (0)

inline std::string Fnv1a64(const std::string& data) {
  std::uint64_t h = 1469598103934665603ull;
  for (const unsigned char c : data) h = (h ^ c) * 1099511628211ull;
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

// The first nan/inf token of a text file, or "".
inline std::string NonFiniteToken(const std::string& text) {
  std::string token;
  for (std::size_t i = 0; i <= text.size(); ++i) {
    const char c = i < text.size() ? text[i] : ' ';
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_') {
      token += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      continue;
    }
    if (token == "nan" || token == "inf" || token == "infinity") return token;
    token.clear();
  }
  return "";
}

// The invariants of an output directory, whatever happened to the run that wrote it: it
// is absent or empty, or it holds exactly one complete set (every file listed in its
// manifest with the listed size and hash, nothing else but the lock), the run id of the
// manifest in summary.json and the .mot header, no temporary file under a final name and
// no non-finite number. Returns the run id ("" for no set).
// `foreign`: files a person put there, which a set carries over without listing them.
inline std::string CheckOutputSet(const fs::path& dir, const std::vector<std::string>& foreign = {}) {
  if (!fs::exists(dir)) return "";
  std::vector<std::string> present;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string rel = e.path().lexically_relative(dir).generic_string();
    EXPECT_EQ(rel.find(".tmp"), std::string::npos) << "temporary file under the final name: " << e.path();
    const bool mine = std::find(foreign.begin(), foreign.end(), rel) != foreign.end();
    if (e.is_regular_file() && rel != ".kinefit.lock" && rel != "manifest.json" && !mine) present.push_back(rel);
  }
  if (!fs::exists(dir / "manifest.json")) {
    EXPECT_TRUE(present.empty()) << dir << " holds files but no manifest";
    return "";
  }
  const nlohmann::json m = nlohmann::json::parse(Slurp(dir / "manifest.json"));
  const std::string run_id = m.at("run_id").get<std::string>();
  std::vector<std::string> listed;
  for (const auto& f : m.at("files")) {
    const std::string rel = f.at("path").get<std::string>();
    listed.push_back(rel);
    const std::string text = Slurp(dir / rel);
    EXPECT_EQ(text.size(), f.at("bytes").get<std::size_t>()) << rel << " is not the file of run " << run_id;
    EXPECT_EQ(Fnv1a64(text), f.at("fnv1a64").get<std::string>()) << rel << " is not the file of run " << run_id;
    if (fs::path(rel).extension() != ".html") EXPECT_EQ(NonFiniteToken(text), "") << rel;
    if (fs::path(rel).filename() == "summary.json") {
      EXPECT_EQ(nlohmann::json::parse(text).at("run_id").get<std::string>(), run_id) << rel;
    }
    if (fs::path(rel).extension() == ".mot" && fs::path(rel).filename() == "joint_angles.mot") {
      EXPECT_NE(text.find("kinefit_run=" + run_id), std::string::npos) << rel;
    }
  }
  std::sort(present.begin(), present.end());
  std::sort(listed.begin(), listed.end());
  EXPECT_EQ(present, listed) << "files of " << dir << " that do not belong to run " << run_id;
  return run_id;
}

// Staging directories left beside `dir` (by a run that was killed).
inline int StagingLeftovers(const fs::path& dir) {
  int n = 0;
  const std::string prefix = "." + dir.filename().string() + ".kinefit-";
  for (const auto& e : fs::directory_iterator(dir.parent_path())) n += e.path().filename().string().rfind(prefix, 0) == 0;
  return n;
}

// A suite's shared synth sit-down trial (v1 markers, 6 s at 25 Hz, in base_/data), made once
// per suite and read-only, plus a scratch directory per test and numbered run logs.
class SynthTrialSuite : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const std::string suite = ::testing::UnitTest::GetInstance()->current_test_suite()->name();
    base_ = fs::temp_directory_path() / ("kinefit_" + suite + "_" + std::to_string(getpid()));
    fs::remove_all(base_);
    fs::create_directories(base_);
    const Outcome r = RunKinefit({"synth", "--sensors", "v1-markers", "--rate", "25", "-o", (base_ / "data").string()},
                                 base_ / "synth.log");
    ASSERT_EQ(r.code, 0) << r.output;
  }
  static void TearDownTestSuite() { fs::remove_all(base_); }

  void SetUp() override {
    dir_ = base_ / ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::create_directories(dir_);
  }

  Outcome Run(const std::vector<std::string>& args) {
    return RunKinefit(args, dir_ / ("run" + std::to_string(++runs_) + ".log"));
  }

  inline static fs::path base_;
  fs::path dir_;
  int runs_ = 0;
};

}  // namespace kinefit::faults
