// SIGINT and SIGTERM during `kinefit ik`: the run stops at the frame, commits a complete
// output set flagged as interrupted (every file holds the same frames, summary.json says
// so) and exits with 128 + the signal's number. Run as a child process.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>

namespace {

namespace fs = std::filesystem;

const std::string kBinary = std::string(KINEFIT_BINARY_DIR) + "/apps/kinefit/kinefit";

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int Lines(const std::string& text) { return static_cast<int>(std::count(text.begin(), text.end(), '\n')); }

fs::path Scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("kinefit_interrupt_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// True once the run is writing frames: its staging directory holds the .mot's rows file.
bool Tracking(const fs::path& parent) {
  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(parent, ec)) {
    if (e.path().filename().string().starts_with(".joint_angles.mot.rows")) return true;
  }
  return false;
}

void InterruptAndCheck(int signal) {
  const fs::path dir = Scratch(std::to_string(signal)), data = dir / "data", out = dir / "out";
  // sit-down at 5 kHz: 30,000 frames, seconds of tracking.
  const std::string synth = kBinary + " synth --model lower-limb --sensors v1-markers --motion sit-down --rate 5000 "
                            "--noise-mm 1 -o " + data.string() + " > /dev/null";
  ASSERT_EQ(std::system(synth.c_str()), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);
    execl(kBinary.c_str(), kBinary.c_str(), "ik", "--model", "lower-limb", "--sensors", "v1-markers", "--data",
          data.c_str(), "-o", out.c_str(), "--no-report", static_cast<char*>(nullptr));
    _exit(127);
  }
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!Tracking(dir) && std::chrono::steady_clock::now() < give_up) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // some frames into the loop
  ASSERT_EQ(::kill(child, signal), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status)) << "the run should exit by itself, not die of the signal";
  EXPECT_EQ(WEXITSTATUS(status), 128 + signal);

  const nlohmann::json summary = nlohmann::json::parse(Slurp(out / "summary.json"));
  EXPECT_EQ(summary["interrupted"], true);
  const int frames = summary["frames"].get<int>();
  EXPECT_GT(frames, 0);
  EXPECT_LT(frames, 30000) << "the run was stopped before the end";
  EXPECT_NE(summary["warnings"].dump().find("interrupted by a signal"), std::string::npos);
  // Every file holds the same frames, complete (after the provenance line and the header).
  EXPECT_EQ(Lines(Slurp(out / "frames.csv")), frames + 2);
  EXPECT_EQ(Lines(Slurp(out / "joint_angles.csv")), frames + 2);
  EXPECT_EQ(Lines(Slurp(out / "segment_poses.csv")), frames + 2);
  EXPECT_EQ(Lines(Slurp(out / "sensor_errors.csv")), frames + 2);
  const std::string mot = Slurp(out / "joint_angles.mot");
  EXPECT_NE(mot.find("\nnRows=" + std::to_string(frames) + "\n"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "manifest.json"));
  for (const auto& e : fs::directory_iterator(dir)) {
    EXPECT_FALSE(e.path().filename().string().ends_with(".tmp")) << "a staging directory was left: " << e.path();
  }
  fs::remove_all(dir);
}

TEST(Interrupt, SigintWritesAFlaggedPartialResult) { InterruptAndCheck(SIGINT); }
TEST(Interrupt, SigtermWritesAFlaggedPartialResult) { InterruptAndCheck(SIGTERM); }

}  // namespace
