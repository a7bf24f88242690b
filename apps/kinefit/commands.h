// Each subcommand lives in its own cmd_<name>.cc and registers itself on the app.
// The CLI only parses arguments into options and calls one library function.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace kinefit::cli {

void RegisterModelCommand(CLI::App& app);
void RegisterSynthCommand(CLI::App& app);
void RegisterDemoCommand(CLI::App& app);

// Exit codes (documented in the README): 0 success, 1 bad input or configuration,
// 2 bad command line, 3 internal error.
constexpr int kExitInput = 1;
constexpr int kExitUsage = 2;
constexpr int kExitInternal = 3;

// Parsers for the option mini-languages shared by synth, ik and demo. Each throws
// kinefit::InputError quoting the option and the expected form.
struct DropoutArg { std::string sensor; double t0_s, t1_s; };
DropoutArg ParseDropoutArg(const std::string& text);        // SENSOR:T0-T1
struct MisplaceArg { std::string sensor; double d_mm[3]; double r_deg[3]; };
MisplaceArg ParseMisplaceArg(const std::string& text);      // SENSOR:dx,dy,dz[:rx,ry,rz]
std::vector<std::string> SplitList(const std::string& text);  // a,b,c

}  // namespace kinefit::cli
