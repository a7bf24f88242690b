// kinefit: puts measured human motion onto a biomechanical model.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <new>

#include <unistd.h>

#include "commands.h"
#include "kinefit/common/error.h"

namespace {

// Last resort: an exception that escapes where it cannot be caught (a destructor, a
// noexcept function) ends the run with a message and an exit code, never SIGABRT.
[[noreturn]] void OnTerminate() {
  const char* stage = kinefit::cli::CurrentStage();
  bool out_of_memory = false;
  if (const std::exception_ptr e = std::current_exception()) {
    try {
      std::rethrow_exception(e);
    } catch (const std::bad_alloc&) {
      out_of_memory = true;
    } catch (...) {
    }
  }
  std::fflush(stdout);
  std::fprintf(stderr, "kinefit: error: %s while %s; the previous outputs are unchanged%s\n",
               out_of_memory ? "out of memory" : "internal error", stage,
               out_of_memory ? " (try a shorter trial, a lower --rate, --no-report, or more memory)" : "");
  std::_Exit(out_of_memory ? kinefit::cli::kExitResource : kinefit::cli::kExitInternal);
}

}  // namespace

int main(int argc, char** argv) {
  std::set_terminate(OnTerminate);
  kinefit::cli::SetCommandLine(argc, argv);
  // A file-size limit (ulimit -f) then fails the write with EFBIG, reported, instead of
  // killing the process with SIGXFSZ.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{"kinefit: calibrate a biomechanical model and track measured motion on it"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "kinefit " KINEFIT_VERSION);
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
  kinefit::cli::RegisterImuPlaceCommand(app);
  kinefit::cli::RegisterBatchCommand(app);
  const char* stage = "starting";
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kinefit::cli::kExitUsage;
  } catch (const kinefit::InputError& e) {
    std::fprintf(stderr, "kinefit: error: %s\n", e.what());
    return kinefit::cli::kExitInput;
  } catch (const kinefit::ResourceError& e) {
    std::fprintf(stderr, "kinefit: error: %s\n", e.what());
    return kinefit::cli::kExitResource;
  } catch (const std::bad_alloc&) {
    stage = kinefit::cli::CurrentStage();
    std::fprintf(stderr, "kinefit: error: out of memory while %s: nothing was written and the previous outputs are "
                         "unchanged (try a shorter trial, a lower --rate, --no-report, or more memory)\n", stage);
    return kinefit::cli::kExitResource;
  } catch (const std::filesystem::filesystem_error& e) {
    std::fprintf(stderr, "kinefit: error: %s\n", e.what());
    return kinefit::cli::kExitInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "kinefit: internal error: %s\n", e.what());
    return kinefit::cli::kExitInternal;
  }
  return kinefit::cli::ExitStatus();
}
