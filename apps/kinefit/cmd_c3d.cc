// `kinefit c3d info FILE`: what is in a C3D file (groups, parameters, counts, rates,
// units, manufacturer, force plates, events).
#include <fmt/format.h>

#include "commands.h"
#include "kinefit/io/c3d.h"

namespace kinefit::cli {

void RegisterC3dCommand(CLI::App& app) {
  auto* c3d = app.add_subcommand("c3d", "Inspect C3D files");
  c3d->require_subcommand(1);
  auto* info = c3d->add_subcommand("info", "Print a C3D file's counts, rates, units, events and every parameter");
  static std::string file;
  info->add_option("file", file, "C3D file")->required();
  info->callback([] { fmt::print("{}", io::DescribeC3d(io::ReadC3d(file))); });
}

}  // namespace kinefit::cli
