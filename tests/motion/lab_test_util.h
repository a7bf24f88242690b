// Helpers for the lab-file and sensor-map tests: those of test_util.h, and running the
// built kinefit binary.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <string>
#include <string_view>
#include <sys/wait.h>

#include "kinefit/common/error.h"
#include "test_util.h"

namespace kinefit::testing {

struct RunResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

// Runs the built kinefit binary with `args` (already quoted as needed).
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
