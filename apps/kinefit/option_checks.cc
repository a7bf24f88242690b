// Option validators shared by the commands; a file of its own so that test harnesses
// that compile one command (tests/calibration/cli_test.cc) can link it too.
#include <fmt/format.h>

#include <cmath>
#include <string>

#include "commands.h"
#include "kinefit/common/text.h"

namespace kinefit::cli {

CLI::Validator Bounded(double lo, double hi, const std::string& unit) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        const auto v = ParseDouble(text);
        if (v && std::isfinite(*v) && *v >= lo && *v <= hi) return {};
        return fmt::format("'{}' is not a number from {:g} to {:g}{}", text, lo, hi, unit.empty() ? "" : " " + unit);
      },
      fmt::format("{:g}..{:g}{}", lo, hi, unit.empty() ? "" : " " + unit));
}

}  // namespace kinefit::cli
