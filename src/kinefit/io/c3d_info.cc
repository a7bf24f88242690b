// `kinefit c3d info`: a readable summary of a C3D file and all its parameters.
#include <fmt/format.h>

#include <algorithm>
#include <iterator>

#include "kinefit/common/error.h"
#include "kinefit/io/c3d.h"
#include "kinefit/io/force_plates.h"

namespace kinefit::io {

namespace {

constexpr std::size_t kMaxShown = 12;  // array elements shown per parameter

std::string_view ProcessorName(C3dFile::Processor p) {
  switch (p) {
    case C3dFile::Processor::kIntel: return "Intel";
    case C3dFile::Processor::kDec: return "DEC";
    case C3dFile::Processor::kMips: return "MIPS";
  }
  return "?";
}

std::string TypeName(int type) {
  switch (type) {
    case -1: return "char";
    case 1: return "byte";
    case 2: return "int16";
    case 4: return "float";
  }
  return fmt::format("type {}", type);
}

std::string Values(const C3dParameter& p) {
  std::string out;
  const std::size_t n = p.type == -1 ? p.strings.size() : p.numbers.size();
  for (std::size_t i = 0; i < std::min(n, kMaxShown); ++i) {
    if (i > 0) out += ", ";
    if (p.type == -1) {
      out += "'" + p.strings[i] + "'";
    } else {
      fmt::format_to(std::back_inserter(out), "{:g}", p.numbers[i]);
    }
  }
  if (n > kMaxShown) fmt::format_to(std::back_inserter(out), ", ... ({} in all)", n);
  return out;
}

std::string Text(const C3dFile& f, std::string_view group, std::string_view name) {
  const C3dParameter* p = f.Find(group, name);
  return p == nullptr || p->strings.empty() ? std::string("-") : p->strings.front();
}

void AppendPlates(const C3dFile& f, std::string& out) {
  std::vector<ForcePlate> plates;
  try {
    plates = ReadForcePlates(f);
  } catch (const InputError& e) {
    fmt::format_to(std::back_inserter(out), "force plates: unreadable: {}\n", e.what());
    return;
  }
  fmt::format_to(std::back_inserter(out), "force plates: {}\n", plates.size());
  for (std::size_t i = 0; i < plates.size(); ++i) {
    const ForcePlate& p = plates[i];
    std::string channels;
    for (int c : p.channels) channels += (channels.empty() ? "" : ",") + f.analog_labels[static_cast<std::size_t>(c)];
    fmt::format_to(std::back_inserter(out), "  plate {}: type {}, centre [{:.4f}, {:.4f}, {:.4f}] m, channels {}\n",
                   i + 1, p.type, p.centre_m.x(), p.centre_m.y(), p.centre_m.z(), channels);
  }
}

}  // namespace

std::string DescribeC3d(const C3dFile& f) {
  std::string out;
  auto o = std::back_inserter(out);
  fmt::format_to(o, "encoding: {} {}\n", ProcessorName(f.processor), f.float_data ? "float" : "int16");
  fmt::format_to(o, "manufacturer: {} {} {}\n", Text(f, "MANUFACTURER", "COMPANY"), Text(f, "MANUFACTURER", "SOFTWARE"),
       Text(f, "MANUFACTURER", "VERSION_LABEL"));
  fmt::format_to(o, "points: {} at {:g} Hz, {} frames from frame {}, units '{}', scale {:g}\n", f.num_points(), f.point_rate_hz,
       f.num_frames(), f.first_frame, f.point_units, f.point_scale);
  fmt::format_to(o, "analog: {} channels at {:g} Hz ({} samples per frame)\n", f.analog.cols(), f.analog_rate_hz,
       f.analog_samples_per_frame);
  AppendPlates(f, out);
  fmt::format_to(o, "events: {}\n", f.events.size());
  for (const auto& e : f.events) fmt::format_to(o, "  {:.4f} s  {} {}\n", e.time_s, e.context, e.label);
  std::string group;
  for (const auto& p : f.parameters) {
    if (p.group != group) {
      group = p.group;
      fmt::format_to(o, "{}\n", group);
    }
    std::string dims;
    for (int d : p.dims) dims += (dims.empty() ? "" : "x") + std::to_string(d);
    fmt::format_to(o, "  {}{} [{}{}]: {}{}\n", p.name, p.locked ? " (locked)" : "", TypeName(p.type), dims.empty() ? "" : " " + dims,
         Values(p), p.description.empty() ? "" : "  -- " + p.description);
  }
  if (!f.warnings.empty()) {
    fmt::format_to(o, "warnings: {}\n", f.warnings.size());
    for (const auto& w : f.warnings) fmt::format_to(o, "  {}\n", w);
  }
  return out;
}

}  // namespace kinefit::io
