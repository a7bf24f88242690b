// Running the built kinefit binary from a test, as a user runs it: its exit status and
// what it printed (stdout and stderr together). The fault tests' child runner
// (faults/fault_util.h) adds time and memory limits on top of this for hostile inputs.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

namespace kinefit::testing {

struct RunResult {
  int exit_code = -1;  // -1: not started, or ended by a signal
  std::string output;  // stdout and stderr
};

// Runs the built kinefit binary with `args` (already quoted as needed: Quoted()).
inline RunResult RunKinefit(const std::string& args) {
  const std::string cmd = std::string("'") + KINEFIT_BINARY_DIR + "/apps/kinefit/kinefit' " + args + " 2>&1";
  RunResult r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buffer{};
  std::size_t n = 0;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) r.output.append(buffer.data(), n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

inline std::string Quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

}  // namespace kinefit::testing
