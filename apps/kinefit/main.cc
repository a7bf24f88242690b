// kinefit: puts measured human motion onto a biomechanical model.
#include <cstdio>
#include <exception>

#include "commands.h"
#include "kinefit/common/error.h"

int main(int argc, char** argv) {
  CLI::App app{"kinefit: calibrate a biomechanical model and track measured motion on it"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "kinefit 0.1.0");
  // Registration list: one line per command.
  kinefit::cli::RegisterModelCommand(app);
  kinefit::cli::RegisterSynthCommand(app);
  kinefit::cli::RegisterDemoCommand(app);
  kinefit::cli::RegisterCalibrateCommand(app);
  kinefit::cli::RegisterIkCommand(app);
  kinefit::cli::RegisterRunCommand(app);
  kinefit::cli::RegisterReportCommand(app);
  kinefit::cli::RegisterConvertCommand(app);
  kinefit::cli::RegisterC3dCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kinefit::cli::kExitUsage;
  } catch (const kinefit::InputError& e) {
    std::fprintf(stderr, "kinefit: error: %s\n", e.what());
    return kinefit::cli::kExitInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "kinefit: internal error: %s\n", e.what());
    return kinefit::cli::kExitInternal;
  }
  return 0;
}
