// Test-only C3D builder: writes files in any of the six encodings, with full control over
// the header and the parameter chain, so the reader's int16, DEC and MIPS paths, its
// quirk handling and its error paths can be exercised on tiny hand-made files. It is
// written independently of the library's writer (FormatC3d) on purpose.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace kinefit::io::testing {

class C3dBuilder {
 public:
  enum class Encoding { kIntel, kDec, kMips };

  struct Param {
    int group_id;
    std::string name;
    int type;  // -1, 1, 2, 4
    std::vector<int> dims;
    std::vector<double> numbers;  // numeric types
    std::string chars;            // char type: the raw bytes (dims[0] per string)
    bool locked = false;
    std::string description;
  };

  Encoding encoding = Encoding::kIntel;
  bool float_data = true;
  int points = 0;
  int analog_channels = 0;
  int samples_per_frame = 0;
  int header_first = 1, header_last = 0;
  int max_gap = 0;
  double scale = -0.1;
  double rate = 100;
  int data_start = 0;  // 0: right after the parameters
  std::vector<std::pair<double, std::string>> header_events;

  std::vector<std::pair<int, std::string>> groups;  // id, name
  std::vector<Param> params;
  // Data in file order, as raw numbers: per frame, points × (x, y, z, residual word) then
  // samples × channels. Stored as int16 or float per `float_data`.
  std::vector<double> data;

  // Byte offsets filled in by Build(), for corrupting the result in tests.
  std::size_t param_start = 512;
  std::vector<std::size_t> entry_offsets;   // start of each entry (groups then params)
  std::vector<std::size_t> offset_words;    // position of each entry's offset word
  std::size_t data_offset = 0;

  void Group(int id, const std::string& name) { groups.emplace_back(id, name); }
  // Numeric parameters: a single value is a scalar, several a 1-D array, unless dims say.
  void Int(int group, const std::string& name, std::vector<double> v, std::vector<int> dims = {}) {
    if (dims.empty() && v.size() != 1) dims = {static_cast<int>(v.size())};
    params.push_back({group, name, 2, std::move(dims), std::move(v), "", false, ""});
  }
  void Float(int group, const std::string& name, std::vector<double> v, std::vector<int> dims = {}) {
    if (dims.empty() && v.size() != 1) dims = {static_cast<int>(v.size())};
    params.push_back({group, name, 4, std::move(dims), std::move(v), "", false, ""});
  }
  void Chars(int group, const std::string& name, const std::vector<std::string>& strings, int length) {
    std::string raw;
    for (const auto& s : strings) raw += (s + std::string(length, ' ')).substr(0, length);
    params.push_back({group, name, -1, {length, static_cast<int>(strings.size())}, {}, raw, false, ""});
  }

  // A minimal valid file skeleton: POINT and ANALOG groups with the usual parameters.
  void Standard(const std::vector<std::string>& labels, int frames, std::string units = "mm") {
    points = static_cast<int>(labels.size());
    header_first = 1;
    header_last = frames;
    Group(1, "POINT");
    Group(2, "ANALOG");
    Int(1, "USED", {static_cast<double>(points)});
    Int(1, "FRAMES", {static_cast<double>(frames)});
    Float(1, "SCALE", {scale});
    Float(1, "RATE", {rate});
    Chars(1, "UNITS", {units}, static_cast<int>(units.size()));
    std::size_t width = 4;  // as most writers: 4 characters, more when a label needs them
    for (const auto& l : labels) width = std::max(width, l.size());
    Chars(1, "LABELS", labels, static_cast<int>(width));
  }

  std::string Build() {
    std::string params_bytes = ParameterBytes();
    const std::size_t blocks = (params_bytes.size() + 511) / 512;
    params_bytes.resize(blocks * 512, '\0');
    params_bytes[2] = static_cast<char>(blocks);
    const int start = data_start ? data_start : static_cast<int>(2 + blocks);
    std::string out(512, '\0');
    out[0] = 2;
    out[1] = 0x50;
    PutWord(out, 2, points);
    PutWord(out, 4, analog_channels * samples_per_frame);
    PutWord(out, 6, header_first);
    PutWord(out, 8, header_last);
    PutWord(out, 10, max_gap);
    PutFloat(out, 12, scale);
    PutWord(out, 16, start);
    PutWord(out, 18, samples_per_frame);
    PutFloat(out, 20, rate);
    PutWord(out, 298, 12345);
    PutWord(out, 300, static_cast<int>(header_events.size()));
    for (std::size_t i = 0; i < header_events.size(); ++i) {
      PutFloat(out, 304 + 4 * i, header_events[i].first);
      for (std::size_t k = 0; k < 4; ++k) out[396 + 4 * i + k] = k < header_events[i].second.size() ? header_events[i].second[k] : ' ';
    }
    out += params_bytes;
    out.resize(static_cast<std::size_t>(start - 1) * 512, '\0');
    data_offset = out.size();
    for (double v : data) {
      if (float_data) {
        AppendFloat(out, v);
      } else {
        AppendWord(out, static_cast<int>(v));
      }
    }
    out.resize((out.size() + 511) / 512 * 512, '\0');
    return out;
  }

 private:
  std::string ParameterBytes() {
    std::string out;
    out += static_cast<char>(1);
    out += static_cast<char>(0x50);
    out += static_cast<char>(0);  // block count, patched by Build()
    out += static_cast<char>(encoding == Encoding::kIntel ? 84 : encoding == Encoding::kDec ? 85 : 86);
    entry_offsets.clear();
    offset_words.clear();
    std::vector<std::string> entries;
    for (const auto& [id, name] : groups) {
      std::string rest;
      rest += static_cast<char>(0);  // empty description
      entries.push_back(Entry(name, -id, false, rest));
    }
    for (const auto& p : params) {
      std::string rest;
      rest += static_cast<char>(p.type);
      rest += static_cast<char>(p.dims.size());
      for (int d : p.dims) rest += static_cast<char>(d);
      if (p.type == -1) {
        rest += p.chars;
      } else {
        for (double v : p.numbers) {
          if (p.type == 1) rest += static_cast<char>(static_cast<int8_t>(v));
          if (p.type == 2) AppendWord(rest, static_cast<int>(v));
          if (p.type == 4) AppendFloat(rest, v);
        }
      }
      rest += static_cast<char>(p.description.size());
      rest += p.description;
      entries.push_back(Entry(p.name, p.group_id, p.locked, rest));
    }
    for (const auto& e : entries) {
      entry_offsets.push_back(param_start + out.size());
      offset_words.push_back(param_start + out.size() + 2 + static_cast<std::size_t>(std::abs(static_cast<int8_t>(e[0]))));
      out += e;
    }
    out += std::string(2, '\0');
    return out;
  }

  std::string Entry(const std::string& name, int group_id, bool locked, const std::string& rest) {
    std::string e;
    const int n = static_cast<int>(name.size());
    e += static_cast<char>(locked ? -n : n);
    e += static_cast<char>(static_cast<int8_t>(group_id));
    e += name;
    AppendWord(e, static_cast<int>(rest.size() + 2));
    e += rest;
    return e;
  }

  void PutWord(std::string& out, std::size_t pos, int v) {
    std::string w;
    AppendWord(w, v);
    out[pos] = w[0];
    out[pos + 1] = w[1];
  }
  void PutFloat(std::string& out, std::size_t pos, double v) {
    std::string w;
    AppendFloat(w, v);
    for (int k = 0; k < 4; ++k) out[pos + k] = w[k];
  }
  void AppendWord(std::string& out, int v) {
    const auto u = static_cast<uint16_t>(static_cast<int16_t>(static_cast<uint16_t>(v & 0xFFFF)));
    if (encoding == Encoding::kMips) {
      out += static_cast<char>(u >> 8);
      out += static_cast<char>(u & 0xFF);
    } else {
      out += static_cast<char>(u & 0xFF);
      out += static_cast<char>(u >> 8);
    }
  }
  void AppendFloat(std::string& out, double v) {
    if (encoding == Encoding::kDec) {
      // VAX F-float: IEEE bits of 4·v, 16-bit words swapped; zero stays zero.
      const uint32_t bits = v == 0 ? 0u : std::bit_cast<uint32_t>(static_cast<float>(v * 4.0));
      const uint8_t c[4] = {static_cast<uint8_t>(bits), static_cast<uint8_t>(bits >> 8),
                            static_cast<uint8_t>(bits >> 16), static_cast<uint8_t>(bits >> 24)};
      out += static_cast<char>(c[2]);
      out += static_cast<char>(c[3]);
      out += static_cast<char>(c[0]);
      out += static_cast<char>(c[1]);
      return;
    }
    const uint32_t bits = std::bit_cast<uint32_t>(static_cast<float>(v));
    for (int k = 0; k < 4; ++k) {
      const int shift = encoding == Encoding::kMips ? 24 - 8 * k : 8 * k;
      out += static_cast<char>((bits >> shift) & 0xFF);
    }
  }
};

}  // namespace kinefit::io::testing
