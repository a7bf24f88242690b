#include "kinefit/io/c3d.h"
#include "kinefit/io/c3d_reader.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cctype>
#include <cstring>
#include <limits>
#include <map>
#include <optional>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/common/text.h"
#include "kinefit/io/lines.h"
#include "kinefit/io/trc.h"

namespace kinefit::io {

using internal::EqualsIgnoreCase;
using internal::Quote;

namespace {

constexpr std::size_t kBlock = 512;
constexpr int kProcessorIntel = 84, kProcessorDec = 85, kProcessorMips = 86;
// The parameter section is at most 255 blocks, so no valid chain has more entries than
// this; the cap only guards the loop.
constexpr int kMaxParameterEntries = 255 * 512 / 4;
// LABELS2, LABELS3, ...: continuation parameters for arrays longer than 255.
constexpr int kMaxContinuations = 1000;
constexpr int kMaxHeaderEvents = 18;

std::string Hex(unsigned value) { return fmt::format("0x{:02x}", value); }

// Reading the layout from the first bytes of a file (C3dReader) went past them: read
// more (at least `need` bytes) and parse again.
struct NeedBytes {
  std::size_t need;
};

// Bounds-checked, processor-aware access to the file's bytes. `data` may be the first
// bytes of a file of `file_size` bytes (C3dReader); reading beyond them throws NeedBytes.
class Bytes {
 public:
  Bytes(std::string_view data, C3dFile::Processor processor, const std::string& file, std::size_t file_size)
      : data_(data), size_(file_size), processor_(processor), file_(file) {}
  Bytes(std::string_view data, C3dFile::Processor processor, const std::string& file)
      : Bytes(data, processor, file, data.size()) {}

  std::size_t size() const { return size_; }

  // Throws unless [pos, pos + n) lies within [0, limit).
  void Need(std::size_t pos, std::size_t n, std::size_t limit, std::string_view what) const {
    if (pos > limit || n > limit - pos) {
      throw InputError::AtByte(file_, static_cast<int64_t>(pos),
                               fmt::format("{}: expected {} bytes before byte {}, got {}", what, n, limit,
                                           pos > limit ? 0 : limit - pos));
    }
  }

  uint8_t U8(std::size_t pos) const {
    if (pos >= data_.size()) [[unlikely]] throw NeedBytes{pos + 1};
    return static_cast<uint8_t>(data_[pos]);
  }
  int8_t I8(std::size_t pos) const { return static_cast<int8_t>(U8(pos)); }
  uint16_t U16(std::size_t pos) const {
    const unsigned a = U8(pos), b = U8(pos + 1);
    return static_cast<uint16_t>(processor_ == C3dFile::Processor::kMips ? (a << 8) | b : a | (b << 8));
  }
  int16_t I16(std::size_t pos) const { return static_cast<int16_t>(U16(pos)); }
  double F32(std::size_t pos) const {
    const uint32_t b0 = U8(pos), b1 = U8(pos + 1), b2 = U8(pos + 2), b3 = U8(pos + 3);
    switch (processor_) {
      case C3dFile::Processor::kIntel:
        return std::bit_cast<float>(b0 | (b1 << 8) | (b2 << 16) | (b3 << 24));
      case C3dFile::Processor::kMips:
        return std::bit_cast<float>((b0 << 24) | (b1 << 16) | (b2 << 8) | b3);
      case C3dFile::Processor::kDec: {
        // VAX F-float: two little-endian 16-bit words, the high-order word first;
        // value = (1 + m/2^23) · 2^(e-129) (the exponent bias differs from IEEE's by 2).
        const uint32_t bits = (((b1 << 8) | b0) << 16) | ((b3 << 8) | b2);
        const int exponent = static_cast<int>((bits >> 23) & 0xFF);
        const uint32_t mantissa = bits & 0x7FFFFF;
        const bool negative = (bits >> 31) != 0;
        if (exponent == 0) return negative ? std::numeric_limits<double>::quiet_NaN() : 0.0;  // reserved operand
        const double v = std::ldexp(1.0 + mantissa / 8388608.0, exponent - 129);
        return negative ? -v : v;
      }
    }
    return 0.0;
  }
  std::string Text(std::size_t pos, std::size_t n) const {
    if (pos + n > data_.size() && data_.size() < size_) throw NeedBytes{pos + n};
    return std::string(data_.substr(pos, n));
  }

 private:
  std::string_view data_;
  std::size_t size_;
  C3dFile::Processor processor_;
  const std::string& file_;
};

// The points of the frame at byte `base` into row `row` of `out`'s points_m (metres;
// NaN where invalid), residuals (-1 where invalid) and camera_masks.
void DecodePoints(const Bytes& b, std::size_t base, const C3dLayout& layout, Eigen::Index row, C3dFile& out) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::size_t word = layout.float_data ? 4 : 2;
  for (std::size_t p = 0; p < layout.points; ++p) {
    const std::size_t at = base + p * 4 * word;
    double xyz[3];
    bool valid;
    int residual_word = 0;
    if (layout.float_data) {
      for (int c = 0; c < 3; ++c) xyz[c] = b.F32(at + 4 * c);
      // The residual word is a 16-bit pattern stored as a float: 65535.0 is -1 (invalid),
      // as BTK reads it (DEC writers store never-measured points that way).
      const double w = b.F32(at + 12);
      const double signed_w = w >= 32768.0 && w < 65536.0 ? w - 65536.0 : w;
      valid = signed_w >= 0 && std::isfinite(xyz[0]) && std::isfinite(xyz[1]) && std::isfinite(xyz[2]);
      if (valid) residual_word = signed_w >= 32767.0 ? 32767 : static_cast<int>(signed_w);
    } else {
      for (int c = 0; c < 3; ++c) xyz[c] = b.I16(at + 2 * c) * layout.scale;
      residual_word = b.I16(at + 6);
      valid = residual_word >= 0;
    }
    const auto pc = static_cast<Eigen::Index>(p);
    if (valid) {
      for (int c = 0; c < 3; ++c) out.points_m(row, 3 * pc + c) = xyz[c] * layout.metres_per_unit;
      out.residuals(row, pc) = (residual_word & 0xFF) * std::abs(layout.scale);
      out.camera_masks(row, pc) = (residual_word >> 8) & 0x7F;
    } else {
      for (int c = 0; c < 3; ++c) out.points_m(row, 3 * pc + c) = nan;
      out.residuals(row, pc) = -1.0;
      out.camera_masks(row, pc) = 0;
    }
  }
}

std::string TrimC3dString(std::string_view s) {
  std::size_t b = 0, e = s.size();
  auto blank = [](char c) { return c == ' ' || c == '\0' || c == '\t' || c == '\r' || c == '\n'; };
  while (b < e && blank(s[b])) ++b;
  while (e > b && blank(s[e - 1])) --e;
  return std::string(s.substr(b, e - b));
}

// int16 parameter words that hold unsigned quantities (frame counts, offsets).
double AsUnsigned16(double v) { return v < 0 ? v + 65536.0 : v; }

std::string ProcessorOrderNote(C3dFile::Processor p) {
  switch (p) {
    case C3dFile::Processor::kDec: return "DEC byte order: the only one in which the header is self-consistent";
    case C3dFile::Processor::kMips: return "MIPS byte order: the only one in which the header is self-consistent";
    case C3dFile::Processor::kIntel: break;
  }
  return "Intel byte order";
}

bool Close(double a, double b, double rel = 1e-6) { return std::abs(a - b) <= rel * std::max(std::abs(a), std::abs(b)); }

struct RawGroup {
  int id;
  std::string name, description;
  bool locked;
};

struct RawParameter {
  int group_id;
  std::size_t data_offset;
  C3dParameter p;
};

class Reader {
 public:
  Reader(std::string_view bytes, const std::string& file) : Reader(bytes, file, bytes.size(), nullptr) {}
  // `bytes` are the first of a file of `file_size` bytes: reads everything but the frames,
  // and where they are into `layout`. Throws NeedBytes when `bytes` are too few.
  Reader(std::string_view bytes, const std::string& file, std::size_t file_size, C3dLayout* layout)
      : bytes_(bytes), file_(file), file_size_(file_size), layout_(layout) {}

  C3dFile Read();

 private:
  void ReadHeaderPointer();
  C3dFile::Processor HeaderOnlyProcessor() const;
  void ReadParameters();
  void Decode();
  std::optional<int64_t> DeclaredHeaderFrames(unsigned first, unsigned last) const;
  unsigned ChooseAnalogValues(unsigned header_values, unsigned samples_per_frame, std::size_t point_bytes,
                              std::size_t word, std::size_t data_begin, std::optional<int64_t> frames);
  void ReadEvents();

  void Warn(std::string message) { out_.warnings.push_back(std::move(message)); }
  const C3dParameter* P(std::string_view group, std::string_view name) const { return out_.Find(group, name); }
  std::optional<double> Scalar(std::string_view group, std::string_view name) const {
    const C3dParameter* p = P(group, name);
    if (p == nullptr || p->numbers.empty() || !std::isfinite(p->numbers.front())) return std::nullopt;
    return p->numbers.front();
  }
  // NAME, NAME2, NAME3, ... concatenated.
  std::vector<std::string> Strings(std::string_view group, std::string_view name) const {
    std::vector<std::string> all;
    for (int k = 1; k <= kMaxContinuations; ++k) {
      const C3dParameter* p = P(group, k == 1 ? std::string(name) : fmt::format("{}{}", name, k));
      if (p == nullptr) break;
      all.insert(all.end(), p->strings.begin(), p->strings.end());
    }
    return all;
  }
  std::vector<double> Numbers(std::string_view group, std::string_view name) const {
    std::vector<double> all;
    for (int k = 1; k <= kMaxContinuations; ++k) {
      const C3dParameter* p = P(group, k == 1 ? std::string(name) : fmt::format("{}{}", name, k));
      if (p == nullptr) break;
      all.insert(all.end(), p->numbers.begin(), p->numbers.end());
    }
    return all;
  }

  uint8_t Byte(std::size_t pos) const {
    if (pos >= bytes_.size()) throw NeedBytes{pos + 1};
    return static_cast<uint8_t>(bytes_[pos]);
  }
  Bytes MakeBytes(C3dFile::Processor p) const { return Bytes(bytes_, p, file_, file_size_); }

  std::string_view bytes_;
  const std::string& file_;
  std::size_t file_size_;
  C3dLayout* layout_;  // non-null: the frames are not read
  C3dFile out_;
  std::optional<Bytes> b_;
  std::size_t param_start_ = 0;
  std::size_t param_blocks_ = 0;
  bool header_only_ = false;  // no parameter section: counts, rate, frames from the header
  // Byte offset of each parameter's data, for error messages ("GROUP:NAME", uppercase).
  std::map<std::string, std::size_t> data_offsets_;

  int64_t OffsetOf(std::string_view group, std::string_view name) const {
    auto it = data_offsets_.find(Key(group, name));
    return it == data_offsets_.end() ? static_cast<int64_t>(param_start_) : static_cast<int64_t>(it->second);
  }
  static std::string Key(std::string_view group, std::string_view name) {
    std::string k = std::string(group) + ":" + std::string(name);
    for (char& c : k) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return k;
  }
};

C3dFile Reader::Read() {
  ReadHeaderPointer();
  ReadParameters();
  Decode();
  return std::move(out_);
}

// Without a parameter section nothing names the processor. Take the first byte order,
// of Intel, DEC and MIPS, in which the header is self-consistent: a data start inside the
// file, first <= last frame, a rate from 0.01 Hz to 1 MHz and a finite non-zero scale
// (the wrong order gives 256-fold counts or denormal/zero floats). None: Intel.
C3dFile::Processor Reader::HeaderOnlyProcessor() const {
  using P = C3dFile::Processor;
  for (const P p : {P::kIntel, P::kDec, P::kMips}) {
    const Bytes b = MakeBytes(p);
    const unsigned first = b.U16(6), last = b.U16(8), start = b.U16(16);
    const double scale = b.F32(12), rate = b.F32(20);
    const bool start_ok = start >= 2 && (static_cast<std::size_t>(start) - 1) * kBlock <= file_size_;
    if (start_ok && first <= last && std::isfinite(rate) && rate >= 0.01 && rate <= 1e6 && std::isfinite(scale) && scale != 0.0) return p;
  }
  return P::kIntel;
}

void Reader::ReadHeaderPointer() {
  const std::size_t size = file_size_;
  if (size == 0) throw InputError::AtByte(file_, 0, "empty file: expected a C3D header of 512 bytes, got 0 bytes");
  if (size < kBlock) {
    throw InputError::AtByte(file_, static_cast<int64_t>(size),
                             fmt::format("truncated header: expected 512 bytes, got {}", size));
  }
  const unsigned param_block = Byte(0);
  const unsigned key = Byte(1);
  if (key != 0x50) {
    throw InputError::AtByte(file_, 1, "not a C3D file: expected the key byte 0x50, got " + Hex(key));
  }
  if (param_block <= 1) {
    // Block 1 is the header itself: such files (PhaseSpace) have no parameter section.
    // BTK and ezc3d read their points from the header.
    out_.processor = HeaderOnlyProcessor();
    Warn(fmt::format("byte 0: the parameter section's block number is {}, so the file has no parameters; "
                     "reading points, rate and frames from the header ({})",
                     param_block, ProcessorOrderNote(out_.processor)));
    header_only_ = true;
    b_.emplace(MakeBytes(out_.processor));
    return;
  }
  param_start_ = (param_block - 1) * kBlock;
  if (param_start_ + 4 > size) {
    throw InputError::AtByte(file_, 0,
                             fmt::format("parameter pointer past the end: block {} starts at byte {}, expected it "
                                         "within the file, got a file of {} bytes",
                                         param_block, param_start_, size));
  }
  param_blocks_ = Byte(param_start_ + 2);
  const unsigned processor = Byte(param_start_ + 3);
  switch (processor) {
    case kProcessorIntel: out_.processor = C3dFile::Processor::kIntel; break;
    case kProcessorDec: out_.processor = C3dFile::Processor::kDec; break;
    case kProcessorMips: out_.processor = C3dFile::Processor::kMips; break;
    default:
      out_.processor = C3dFile::Processor::kIntel;
      Warn(fmt::format("byte {}: unknown processor type {} (expected 84 Intel, 85 DEC or 86 MIPS); assuming Intel",
                       param_start_ + 3, processor));
  }
  b_.emplace(MakeBytes(out_.processor));
}

void Reader::ReadParameters() {
  if (header_only_) return;
  const Bytes& b = *b_;
  const std::size_t declared_end = param_start_ + param_blocks_ * kBlock;
  std::size_t section_end = declared_end;
  // Some writers' parameters run past the declared block count, up to the data (BTK and
  // ezc3d read on): allow up to the data start, and say so if they do.
  const std::size_t data_begin = b.U16(16) == 0 ? 0 : (std::size_t{b.U16(16)} - 1) * kBlock;
  if (param_blocks_ == 0) {
    Warn("the parameter section declares 0 blocks; reading parameters up to the end of the file");
    section_end = b.size();
  } else if (section_end > b.size()) {
    Warn(fmt::format("the parameter section declares {} blocks (up to byte {}) but the file has {} bytes",
                     param_blocks_, section_end, b.size()));
    section_end = b.size();
  } else if (data_begin > section_end) {
    section_end = std::min(data_begin, b.size());
  }
  std::size_t read_end = 0;  // the end of the last entry read

  std::vector<RawGroup> groups;
  std::vector<RawParameter> params;
  std::size_t pos = param_start_ + 4;
  for (int entries = 0;; ++entries) {
    if (entries >= kMaxParameterEntries) {
      throw InputError::AtByte(file_, static_cast<int64_t>(pos),
                               fmt::format("corrupt parameter section: expected at most {} entries, got more", entries));
    }
    if (pos + 2 > section_end) break;  // section ends without a terminator: accepted
    const int name_length = b.I8(pos);
    const int group_id = b.I8(pos + 1);
    if (name_length == 0) break;  // the conventional terminator
    if (group_id == 0) {
      Warn(fmt::format("byte {}: parameter entry with group id 0; treating it as the end of the parameters", pos));
      break;
    }
    const std::size_t n = static_cast<std::size_t>(std::abs(name_length));
    b.Need(pos + 2, n + 2, section_end, "corrupt parameter section: name and offset run past the section end");
    const std::string name = b.Text(pos + 2, n);
    for (char c : name) {
      if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7E) {
        throw InputError::AtByte(file_, static_cast<int64_t>(pos + 2),
                                 "corrupt parameter section: expected a name of printable characters, got " +
                                     Quote(name));
      }
    }
    const std::size_t offset_pos = pos + 2 + n;
    const int offset = b.I16(offset_pos);
    std::size_t body = offset_pos + 2;
    if (group_id < 0) {
      b.Need(body, 1, section_end, fmt::format("group '{}': description length", name));
      const std::size_t dl = b.U8(body);
      b.Need(body + 1, dl, section_end, fmt::format("group '{}': description", name));
      for (const auto& g : groups) {
        if (g.id == -group_id) {
          throw InputError::AtByte(file_, static_cast<int64_t>(pos),
                                   fmt::format("corrupt parameter section: group id {} defined twice: expected "
                                               "unique group ids, got '{}' and '{}'",
                                               -group_id, g.name, name));
        }
      }
      groups.push_back({-group_id, name, TrimC3dString(b.Text(body + 1, dl)), name_length < 0});
      read_end = body + 1 + dl;
    } else {
      b.Need(body, 2, section_end, fmt::format("parameter '{}': type and dimensions", name));
      const int type = b.I8(body);
      const std::size_t n_dims = b.U8(body + 1);
      if (type != -1 && type != 1 && type != 2 && type != 4) {
        throw InputError::AtByte(file_, static_cast<int64_t>(body),
                                 fmt::format("parameter '{}': expected type -1, 1, 2 or 4, got {}", name, type));
      }
      if (n_dims > 7) {
        throw InputError::AtByte(file_, static_cast<int64_t>(body + 1),
                                 fmt::format("parameter '{}': expected at most 7 dimensions, got {}", name, n_dims));
      }
      b.Need(body + 2, n_dims, section_end, fmt::format("parameter '{}': dimensions", name));
      RawParameter raw{group_id, body + 2 + n_dims, {}};
      C3dParameter& p = raw.p;
      p.name = name;
      p.type = type;
      p.locked = name_length < 0;
      std::size_t count = 1;  // at most 255^7 < 2^56: no overflow
      for (std::size_t d = 0; d < n_dims; ++d) {
        p.dims.push_back(b.U8(body + 2 + d));
        count *= static_cast<std::size_t>(p.dims.back());
      }
      const std::size_t element = static_cast<std::size_t>(std::abs(type));
      const std::size_t data = body + 2 + n_dims;
      b.Need(data, count * element + 1, section_end, fmt::format("parameter '{}': data", name));
      if (type == -1) {
        const std::size_t length = n_dims == 0 ? 1 : static_cast<std::size_t>(p.dims[0]);
        const std::size_t strings = length == 0 ? 0 : count / length;
        for (std::size_t s = 0; s < strings; ++s) p.strings.push_back(TrimC3dString(b.Text(data + s * length, length)));
      } else {
        p.numbers.reserve(count);
        for (std::size_t k = 0; k < count; ++k) {
          const std::size_t at = data + k * element;
          p.numbers.push_back(type == 1 ? b.I8(at) : type == 2 ? b.I16(at) : b.F32(at));
        }
      }
      const std::size_t desc = data + count * element;
      const std::size_t dl = b.U8(desc);
      b.Need(desc + 1, dl, section_end, fmt::format("parameter '{}': description", name));
      p.description = TrimC3dString(b.Text(desc + 1, dl));
      params.push_back(std::move(raw));
      read_end = desc + 1 + dl;
    }
    if (offset == 0) break;  // the last entry
    const int64_t next = static_cast<int64_t>(offset_pos) + offset;
    if (next <= static_cast<int64_t>(pos)) {
      throw InputError::AtByte(file_, static_cast<int64_t>(offset_pos),
                               fmt::format("corrupt parameter section: the offset after '{}' points back: "
                                           "expected an offset to a later byte, got {} (to byte {})",
                                           name, offset, next));
    }
    if (static_cast<std::size_t>(next) + 2 > section_end) {
      // Some writers leave garbage in the last entry's offset (c3d.org's sgi_int.c3d).
      if (static_cast<std::size_t>(next) > section_end) {
        Warn(fmt::format("byte {}: the offset after '{}' points past the parameter section (byte {} > {}); "
                         "treating '{}' as the last parameter",
                         offset_pos, name, next, section_end, name));
      }
      break;
    }
    pos = static_cast<std::size_t>(next);
  }

  if (param_blocks_ > 0 && read_end > declared_end) {
    Warn(fmt::format("the parameter section declares {} blocks (up to byte {}) but its parameters run to byte {}; "
                     "read them up to the data start (byte {})",
                     param_blocks_, declared_end, read_end, section_end));
  }
  bool has_point_group = false;
  for (const auto& g : groups) has_point_group = has_point_group || EqualsIgnoreCase(g.name, "POINT");
  if (groups.empty() && params.empty()) {
    Warn(fmt::format("byte {}: the parameter section is empty; reading points, rate and frames from the header",
                     param_start_ + 4));
    header_only_ = true;
  } else if (!has_point_group) {
    // Analog-only recordings: the header still gives the (zero) point count.
    Warn(fmt::format("no POINT group ({} groups, {} parameters); point count, rate and frames from the header",
                     groups.size(), params.size()));
  }
  std::map<int, std::string> group_names;
  for (const auto& g : groups) group_names[g.id] = g.name;
  std::map<int, bool> warned;
  int duplicates = 0;
  for (auto& raw : params) {
    auto it = group_names.find(raw.group_id);
    if (it == group_names.end()) {
      if (!warned[raw.group_id]) {
        Warn(fmt::format("parameter '{}' belongs to group id {}, which is not defined; naming it GROUP{}", raw.p.name,
                         raw.group_id, raw.group_id));
        warned[raw.group_id] = true;
      }
      raw.p.group = fmt::format("GROUP{}", raw.group_id);
    } else {
      raw.p.group = it->second;
    }
    // The offsets map doubles as the set of names seen (Find would be quadratic).
    if (!data_offsets_.emplace(Key(raw.p.group, raw.p.name), raw.data_offset).second) {
      if (++duplicates <= 5) {
        Warn(fmt::format("parameter {}:{} appears more than once; using the first", raw.p.group, raw.p.name));
      }
    }
    out_.parameters.push_back(std::move(raw.p));
  }
  if (duplicates > 5) Warn(fmt::format("{} parameters appear more than once in all", duplicates));
}

// The frame count the header or POINT:FRAMES declares, before any check against the data.
std::optional<int64_t> Reader::DeclaredHeaderFrames(unsigned first, unsigned last) const {
  if ((first != 0 || last != 0) && last + 1 >= first) return static_cast<int64_t>(last) + 1 - first;
  const C3dParameter* frames = P("POINT", "FRAMES");
  if (frames == nullptr || frames->numbers.empty() || !std::isfinite(frames->numbers[0])) return std::nullopt;
  // int16 that wraps above 32767, or a float in files beyond 65535 frames.
  const double v = frames->type == 2 ? AsUnsigned16(frames->numbers[0]) : frames->numbers[0];
  if (v < 0 || v > std::numeric_limits<int32_t>::max()) return std::nullopt;
  return static_cast<int64_t>(v);
}

// Header word 4 (analog values per frame) against ANALOG:USED × samples per frame: when
// they disagree, the layout that fills the data section (less than one block over) is
// the file's: writers leave one or the other stale.
unsigned Reader::ChooseAnalogValues(unsigned header_values, unsigned samples_per_frame, std::size_t point_bytes,
                                    std::size_t word, std::size_t data_begin, std::optional<int64_t> frames) {
  const std::optional<double> used = Scalar("ANALOG", "USED");
  if (!used || *used < 0 || *used > 65535 || samples_per_frame == 0) return header_values;
  const auto param_values = static_cast<uint64_t>(AsUnsigned16(*used)) * samples_per_frame;
  if (param_values == header_values || param_values > 65535) return header_values;
  const std::size_t size = b_->size();
  auto over = [&](uint64_t values) -> std::optional<int64_t> {
    if (!frames || *frames > std::numeric_limits<int32_t>::max() || data_begin >= size) return std::nullopt;
    // At most 2^31 frames of 1.3 MB: below 2^62, no overflow.
    const int64_t need = *frames * static_cast<int64_t>(point_bytes + values * word);
    const int64_t rest = static_cast<int64_t>(size - data_begin) - need;
    return rest >= 0 && rest < static_cast<int64_t>(kBlock) ? std::optional<int64_t>(rest) : std::nullopt;
  };
  const std::optional<int64_t> header_over = over(header_values), param_over = over(param_values);
  const std::string both = fmt::format("the header says {} analog values per frame, ANALOG:USED × samples per frame "
                                       "= {} × {} = {}",
                                       header_values, AsUnsigned16(*used), samples_per_frame, param_values);
  if (param_over && !header_over) {
    Warn(fmt::format("{}; the file size fits {} frames of the parameters' layout ({} bytes over) and not the "
                     "header's: reading {} values per frame",
                     both, *frames, *param_over, param_values));
    return static_cast<unsigned>(param_values);
  }
  if (header_over && !param_over) {
    Warn(fmt::format("{}; the file size fits {} frames of the header's layout ({} bytes over) and not the "
                     "parameters': reading {} values per frame",
                     both, *frames, *header_over, header_values));
  } else {
    Warn(fmt::format("{}; the file size does not tell which is right; following the header", both));
  }
  return header_values;
}

void Reader::Decode() {
  const Bytes& b = *b_;
  const std::size_t size = b.size();

  // --- Header -------------------------------------------------------------------------
  const unsigned header_points = b.U16(2);
  const unsigned header_analog_values = b.U16(4);  // channels × samples per frame
  const unsigned header_first = b.U16(6);
  const unsigned header_last = b.U16(8);
  out_.max_interpolation_gap = b.U16(10);
  const double header_scale = b.F32(12);
  const unsigned header_data_start = b.U16(16);
  unsigned samples_per_frame = b.U16(18);
  const double header_rate = b.F32(20);

  // Points: the header's count defines the data layout.
  const std::size_t n_points = header_points;
  if (const auto used = Scalar("POINT", "USED"); used && AsUnsigned16(*used) != n_points) {
    Warn(fmt::format("POINT:USED = {} but the header says {} points; following the header (it defines the "
                     "data layout)",
                     AsUnsigned16(*used), n_points));
  }

  // Scale (its sign selects int16 or float storage).
  double scale = header_scale;
  const std::optional<double> param_scale = Scalar("POINT", "SCALE");
  if (!std::isfinite(scale) || scale == 0) {
    if (param_scale && *param_scale != 0) {
      Warn(fmt::format("header scale is {}; using POINT:SCALE = {}", scale, *param_scale));
      scale = *param_scale;
    } else if (!std::isfinite(scale)) {
      Warn("header scale is not a number and there is no POINT:SCALE; assuming float data");
      scale = -1.0;
    }
  } else if (param_scale && !Close(*param_scale, scale)) {
    Warn(fmt::format("POINT:SCALE = {} but the header says {}; following the header", *param_scale, scale));
  }
  out_.point_scale = scale;
  out_.float_data = scale < 0;
  if (!out_.float_data && scale == 0 && n_points > 0) Warn("point scale is 0: every int16 coordinate reads as 0");

  // Rate.
  const std::optional<double> param_rate = Scalar("POINT", "RATE");
  double rate = header_rate;
  if (!std::isfinite(rate) || rate <= 0) {
    if (param_rate && *param_rate > 0) {
      Warn(fmt::format("byte 20: the header's frame rate is {}; using POINT:RATE = {} Hz", header_rate, *param_rate));
      rate = *param_rate;
    } else {
      Warn(fmt::format("no valid frame rate (header {}, POINT:RATE {}); point_rate_hz = 0", header_rate,
                       param_rate ? fmt::format("{}", *param_rate) : std::string("absent")));
      rate = 0;
    }
  } else if (param_rate && !Close(*param_rate, rate)) {
    Warn(fmt::format("POINT:RATE = {} but the header says {} Hz; following the header", *param_rate, rate));
  }
  out_.point_rate_hz = rate;

  // Data start.
  std::size_t data_start = header_data_start;
  if (const auto param_start = Scalar("POINT", "DATA_START")) {
    const double v = AsUnsigned16(*param_start);
    const std::size_t p = v >= 0 && v <= 65535 ? static_cast<std::size_t>(v) : 0;
    if (data_start == 0 && p > 0) {
      data_start = p;
    } else if (p != data_start) {
      Warn(fmt::format("POINT:DATA_START = {} but the header says block {}; following the header", p, data_start));
    }
  }
  const std::size_t data_begin = data_start == 0 ? size : (data_start - 1) * kBlock;
  const std::size_t word = out_.float_data ? 4 : 2;

  // Analog layout.
  const unsigned analog_values = ChooseAnalogValues(header_analog_values, samples_per_frame, n_points * 4 * word,
                                                    word, data_begin, DeclaredHeaderFrames(header_first, header_last));
  std::size_t n_channels = 0;
  if (analog_values > 0) {
    if (samples_per_frame == 0) {
      const std::optional<double> used = Scalar("ANALOG", "USED");
      if (used && *used > 0 && *used <= 65535 && analog_values % static_cast<unsigned>(*used) == 0) {
        samples_per_frame = analog_values / static_cast<unsigned>(*used);
        Warn(fmt::format("header has 0 analog samples per frame; {} from ANALOG:USED", samples_per_frame));
      } else {
        Warn(fmt::format("header has {} analog values per frame but 0 samples per frame; analog data skipped",
                         analog_values));
      }
    }
    if (samples_per_frame > 0) {
      n_channels = analog_values / samples_per_frame;
      if (analog_values % samples_per_frame != 0) {
        Warn(fmt::format("{} analog values per frame is not a multiple of {} samples per frame; reading {} "
                         "channels",
                         analog_values, samples_per_frame, n_channels));
      }
    }
    if (const auto used = Scalar("ANALOG", "USED"); used && AsUnsigned16(*used) != n_channels) {
      Warn(fmt::format("ANALOG:USED = {} but the header holds {} channels; following the header",
                       AsUnsigned16(*used), n_channels));
    }
  } else if (const auto used = Scalar("ANALOG", "USED"); used && *used > 0) {
    Warn(fmt::format("ANALOG:USED = {} but the header has no analog data; no analog read", *used));
  }
  if (n_channels == 0) samples_per_frame = 0;
  out_.analog_samples_per_frame = static_cast<int>(samples_per_frame);
  out_.analog_rate_hz = rate * samples_per_frame;
  if (n_channels > 0) {
    if (const auto analog_rate = Scalar("ANALOG", "RATE"); analog_rate && !Close(*analog_rate, out_.analog_rate_hz)) {
      Warn(fmt::format("ANALOG:RATE = {} but frame rate × samples per frame = {}; following the header", *analog_rate,
                       out_.analog_rate_hz));
    }
  }

  const std::size_t values_per_frame = 4 * n_points + analog_values;
  const std::size_t frame_bytes = values_per_frame * word;
  if (data_start == 0 && frame_bytes > 0) {
    throw InputError::AtByte(file_, 16, "expected the data section's block number (>= 1), got 0");
  }
  if (frame_bytes > 0 && data_begin > size && DeclaredHeaderFrames(header_first, header_last).value_or(1) > 0) {
    throw InputError::AtByte(file_, 16,
                             fmt::format("the data section starts at block {} (byte {}), past the end of the file "
                                         "({} bytes): expected a block within the file",
                                         data_start, data_begin, size));
  }
  if (frame_bytes > 0 && !(rate > 0)) {
    throw InputError::AtByte(file_, 20,
                             fmt::format("expected a positive frame rate, got {} in the header and POINT:RATE {}",
                                         header_rate, param_rate ? fmt::format("{}", *param_rate) : "absent"));
  }
  if (data_begin < param_start_ + 4 && frame_bytes > 0) {
    Warn(fmt::format("the data section (block {}) starts before the parameter section's end", data_start));
  }

  // --- Frame count: what the header and parameters declare, clipped to what the file holds.
  const std::size_t held = frame_bytes == 0 ? std::numeric_limits<std::size_t>::max()
                           : data_begin >= size ? 0
                                                : (size - data_begin) / frame_bytes;
  struct Declared {
    std::string source;
    int64_t frames;
    int64_t first;
  };
  std::vector<Declared> declared;
  constexpr int64_t kMaxFrames = std::numeric_limits<int>::max();
  const C3dParameter* trial_start = P("TRIAL", "ACTUAL_START_FIELD");
  const C3dParameter* trial_end = P("TRIAL", "ACTUAL_END_FIELD");
  std::optional<int64_t> trial_first;
  {
    // Two int16 words, low word first: 32-bit frame numbers for recordings beyond 65535.
    auto field = [](const C3dParameter* p) -> std::optional<int64_t> {
      if (p == nullptr || p->type != 2 || p->numbers.size() < 2) return std::nullopt;
      return static_cast<int64_t>(AsUnsigned16(p->numbers[0])) +
             (static_cast<int64_t>(AsUnsigned16(p->numbers[1])) << 16);
    };
    const std::optional<int64_t> s = field(trial_start), e = field(trial_end);
    if (s && e) {
      const int64_t count = *e - *s + 1;
      if (count > kMaxFrames || *s > kMaxFrames) {
        throw InputError::AtByte(file_, OffsetOf("TRIAL", "ACTUAL_END_FIELD"),
                                 fmt::format("absurd frame count in TRIAL:ACTUAL_START_FIELD/END_FIELD: expected at "
                                             "most {} frames, got frames {}..{}",
                                             kMaxFrames, *s, *e));
      }
      if (count >= 0) {
        declared.push_back({"TRIAL:ACTUAL_START_FIELD/END_FIELD", count, *s});
        trial_first = *s;
      } else {
        Warn(fmt::format("TRIAL:ACTUAL_START_FIELD/END_FIELD give frames {}..{}; ignored", *s, *e));
      }
    }
  }
  if (header_first != 0 || header_last != 0) {
    const int64_t count = static_cast<int64_t>(header_last) - static_cast<int64_t>(header_first) + 1;
    if (count >= 0) {
      declared.push_back({"header", count, header_first});
    } else if (trial_first) {
      // 16-bit header frame numbers wrap in long recordings; TRIAL holds the real ones.
      Warn(fmt::format("header frame range {}..{} is negative; using TRIAL:ACTUAL_START_FIELD/END_FIELD",
                       header_first, header_last));
    } else {
      throw InputError::AtByte(file_, 8,
                               fmt::format("negative frame count: expected the header's last frame >= its first "
                                           "frame - 1, got first frame {}, last frame {}",
                                           header_first, header_last));
    }
  }
  if (const C3dParameter* frames = P("POINT", "FRAMES"); frames && !frames->numbers.empty()) {
    // int16 that wraps above 32767, or a float in files beyond 65535 frames.
    const double v = frames->type == 2 ? AsUnsigned16(frames->numbers[0]) : frames->numbers[0];
    if (!std::isfinite(v) || v < 0 || v > static_cast<double>(kMaxFrames)) {
      throw InputError::AtByte(file_, OffsetOf("POINT", "FRAMES"),
                               fmt::format("absurd POINT:FRAMES: expected a count between 0 and {}, got {}",
                                           kMaxFrames, v));
    }
    declared.push_back({"POINT:FRAMES", static_cast<int64_t>(v), -1});
  }
  // The largest declared count the file can hold; else what it holds.
  std::size_t n_frames = 0;
  std::string chosen;
  int64_t first = header_first > 0 ? header_first : 1;
  for (const auto& d : declared) {
    const auto frames = static_cast<std::size_t>(d.frames);
    if (d.frames >= 0 && frames <= held && (chosen.empty() || frames > n_frames)) {
      n_frames = frames;
      chosen = d.source;
      if (d.first > 0) first = d.first;
    }
  }
  if (chosen.empty()) {
    if (declared.empty()) {
      n_frames = frame_bytes == 0 ? 0 : held;
      if (frame_bytes > 0) Warn(fmt::format("no frame count in the header or parameters; the file holds {} frames", held));
    } else {
      n_frames = held;
      int64_t most = 0;
      for (const auto& d : declared) most = std::max(most, d.frames);
      Warn(fmt::format("the file is shorter than declared: {} frames declared ({}), the data hold {}; reading {}",
                       most, declared.front().source, held, held));
    }
  } else {
    for (const auto& d : declared) {
      if (static_cast<std::size_t>(d.frames) != n_frames) {
        Warn(fmt::format("{} declares {} frames but {} declares {} (and the data hold them); reading {}", d.source,
                         d.frames, chosen, n_frames, n_frames));
      }
    }
  }
  if (n_frames > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    throw InputError::AtByte(file_, 8, fmt::format("absurd frame count: expected at most {}, got {}",
                                                  std::numeric_limits<int>::max(), n_frames));
  }
  if (trial_first && *trial_first != first && header_first == (*trial_first & 0xFFFF)) first = *trial_first;
  out_.first_frame = static_cast<int>(std::min<int64_t>(first, std::numeric_limits<int>::max()));
  if (frame_bytes > 0 && data_begin < size) {
    const std::size_t used_bytes = n_frames * frame_bytes;
    const std::size_t extra = size - data_begin - used_bytes;
    if (extra >= kBlock) {
      Warn(fmt::format("{} bytes after the last frame ({} frames) are ignored", extra, n_frames));
    }
  }

  // --- Labels and units -------------------------------------------------------------
  out_.point_labels = Strings("POINT", "LABELS");
  if (out_.point_labels.size() < n_points) {
    Warn(fmt::format("POINT:LABELS has {} labels for {} points; naming the rest POINT<N>", out_.point_labels.size(),
                     n_points));
    for (std::size_t i = out_.point_labels.size(); i < n_points; ++i) out_.point_labels.push_back(fmt::format("POINT{}", i + 1));
  }
  out_.point_labels.resize(n_points);
  for (std::size_t i = 0; i < n_points; ++i) {
    if (out_.point_labels[i].empty()) out_.point_labels[i] = fmt::format("POINT{}", i + 1);
  }
  out_.point_descriptions = Strings("POINT", "DESCRIPTIONS");
  out_.point_descriptions.resize(n_points);
  {
    const std::vector<std::string> units = Strings("POINT", "UNITS");
    out_.point_units = units.empty() ? std::string() : units.front();
  }
  double metres_per_unit = MetresPerUnit(out_.point_units);
  if (metres_per_unit == 0) {
    if (n_points > 0) {
      Warn(out_.point_units.empty() ? std::string("no POINT:UNITS; assuming mm")
                                    : "unknown POINT:UNITS " + Quote(out_.point_units) + "; assuming mm");
    }
    metres_per_unit = 1e-3;
  }
  out_.analog_labels = Strings("ANALOG", "LABELS");
  if (out_.analog_labels.size() < n_channels) {
    Warn(fmt::format("ANALOG:LABELS has {} labels for {} channels; naming the rest ANALOG<N>",
                     out_.analog_labels.size(), n_channels));
  }
  out_.analog_labels.resize(n_channels);
  for (std::size_t i = 0; i < n_channels; ++i) {
    if (out_.analog_labels[i].empty()) out_.analog_labels[i] = fmt::format("ANALOG{}", i + 1);
  }
  out_.analog_descriptions = Strings("ANALOG", "DESCRIPTIONS");
  out_.analog_descriptions.resize(n_channels);
  out_.analog_units = Strings("ANALOG", "UNITS");
  out_.analog_units.resize(n_channels);

  // Analog scaling.
  std::vector<double> analog_scale = Numbers("ANALOG", "SCALE");
  std::vector<double> analog_offset = Numbers("ANALOG", "OFFSET");
  double gen_scale = Scalar("ANALOG", "GEN_SCALE").value_or(1.0);
  bool unsigned_analog = false;
  if (const C3dParameter* format = P("ANALOG", "FORMAT"); format && !format->strings.empty()) {
    unsigned_analog = EqualsIgnoreCase(format->strings.front(), "UNSIGNED");
  }
  if (n_channels > 0) {
    if (analog_scale.size() < n_channels) {
      Warn(fmt::format("ANALOG:SCALE has {} values for {} channels; using 1 for the rest", analog_scale.size(),
                       n_channels));
      analog_scale.resize(n_channels, 1.0);
    }
    if (analog_offset.size() < n_channels) {
      Warn(fmt::format("ANALOG:OFFSET has {} values for {} channels; using 0 for the rest", analog_offset.size(),
                       n_channels));
      analog_offset.resize(n_channels, 0.0);
    }
    if (!std::isfinite(gen_scale)) {
      Warn("ANALOG:GEN_SCALE is not finite; using 1");
      gen_scale = 1.0;
    }
    if (unsigned_analog) {
      for (double& o : analog_offset) o = AsUnsigned16(o);
    }
  }

  // --- Data -------------------------------------------------------------------------
  const C3dLayout layout{data_begin, frame_bytes, n_frames, n_points, out_.processor, out_.float_data, scale, metres_per_unit};
  if (layout_ != nullptr) *layout_ = layout;
  const std::size_t frames_in_memory = layout_ != nullptr ? 0 : n_frames;
  const auto np = static_cast<Eigen::Index>(n_points);
  out_.points_m.resize(static_cast<Eigen::Index>(frames_in_memory), 3 * np);
  out_.residuals.resize(static_cast<Eigen::Index>(frames_in_memory), np);
  out_.camera_masks.resize(static_cast<Eigen::Index>(frames_in_memory), np);
  const auto n_samples = static_cast<Eigen::Index>(frames_in_memory * samples_per_frame);
  out_.analog.resize(n_samples, static_cast<Eigen::Index>(n_channels));
  // Frames without points or analog carry no bytes: nothing to read (and their count may
  // be large).
  const std::size_t frames_to_read = frame_bytes == 0 ? 0 : frames_in_memory;
  for (std::size_t f = 0; f < frames_to_read; ++f) {
    const std::size_t base = data_begin + f * frame_bytes;
    DecodePoints(b, base, layout, static_cast<Eigen::Index>(f), out_);
    const std::size_t analog_base = base + 4 * n_points * word;
    for (std::size_t s = 0; s < samples_per_frame; ++s) {
      const auto row = static_cast<Eigen::Index>(f * samples_per_frame + s);
      for (std::size_t c = 0; c < n_channels; ++c) {
        const std::size_t at = analog_base + (s * n_channels + c) * word;
        const double raw = out_.float_data ? b.F32(at) : unsigned_analog ? double(b.U16(at)) : double(b.I16(at));
        out_.analog(row, static_cast<Eigen::Index>(c)) = (raw - analog_offset[c]) * analog_scale[c] * gen_scale;
      }
    }
  }

  // --- Events -------------------------------------------------------------------------
  ReadEvents();
  {
    const std::size_t group_events = out_.events.size();
    unsigned n = b.U16(300);
    if (n > kMaxHeaderEvents) {
      Warn(fmt::format("header declares {} events; at most {} fit, reading {}", n, kMaxHeaderEvents, kMaxHeaderEvents));
      n = kMaxHeaderEvents;
    }
    for (unsigned i = 0; i < n; ++i) {
      const double t = b.F32(304 + 4 * i);
      const std::string label = TrimC3dString(b.Text(396 + 4 * i, 4));
      if (!std::isfinite(t) || t < 0) {
        Warn(fmt::format("header event {} ('{}') has an invalid time {}; skipped", i + 1, label, t));
        continue;
      }
      bool duplicate = false;
      for (std::size_t e = 0; e < group_events && !duplicate; ++e) {
        const auto& ev = out_.events[e];
        duplicate = std::abs(ev.time_s - t) < 1e-3 &&
                    EqualsIgnoreCase(std::string_view(ev.label).substr(0, std::min(ev.label.size(), label.size())), label);
      }
      if (!duplicate) out_.events.push_back({"", label, t});
    }
  }
  std::stable_sort(out_.events.begin(), out_.events.end(),
                   [](const C3dEvent& a, const C3dEvent& b2) { return a.time_s < b2.time_s; });

  if (auto w = internal::DuplicateWarning(out_.point_labels, "point label", "PointIndex() finds the first")) {
    Warn(std::move(*w));
  }
}

void Reader::ReadEvents() {
  // Some writers name the group EVENTS (ezc3d reads both).
  for (const std::string_view group : {std::string_view("EVENT"), std::string_view("EVENTS")}) {
    if (P(group, "LABELS") == nullptr && P(group, "TIMES") == nullptr) continue;
    const std::vector<std::string> labels = Strings(group, "LABELS");
    const std::vector<std::string> contexts = Strings(group, "CONTEXTS");
    const std::vector<double> times = Numbers(group, "TIMES");
    std::size_t n = labels.size();
    if (const auto used = Scalar(group, "USED")) {
      n = static_cast<std::size_t>(std::clamp(AsUnsigned16(*used), 0.0, 65535.0));
    }
    const std::size_t available = std::min(labels.size(), times.size() / 2);
    if (n > available) {
      Warn(fmt::format("{0}:USED = {1} but {0}:LABELS/TIMES hold {2} events; reading {2}", group, n, available));
      n = available;
    }
    for (std::size_t i = 0; i < n; ++i) {
      const double t = times[2 * i] * 60.0 + times[2 * i + 1];
      if (!std::isfinite(t)) {
        Warn(fmt::format("event {} ('{}') has a non-finite time; skipped", i + 1, labels[i]));
        continue;
      }
      out_.events.push_back({i < contexts.size() ? contexts[i] : std::string(), labels[i], t});
    }
    break;  // one group: the second would repeat the first
  }
}

}  // namespace

const C3dParameter* C3dFile::Find(std::string_view group, std::string_view name) const {
  for (const auto& p : parameters) {
    if (EqualsIgnoreCase(p.group, group) && EqualsIgnoreCase(p.name, name)) return &p;
  }
  return nullptr;
}

int C3dFile::PointIndex(std::string_view label) const {
  for (std::size_t i = 0; i < point_labels.size(); ++i) {
    if (point_labels[i] == label) return static_cast<int>(i);
  }
  return -1;
}

int C3dFile::AnalogIndex(std::string_view label) const {
  for (std::size_t i = 0; i < analog_labels.size(); ++i) {
    if (analog_labels[i] == label) return static_cast<int>(i);
  }
  return -1;
}

namespace {
// A read past the end of the whole file: the bounds checks before it should have named it.
InputError NeedBytesAtEnd(const std::string& file, const NeedBytes& n) {
  return InputError::AtByte(file, static_cast<int64_t>(n.need - 1), "expected more bytes: the file ends here");
}
}  // namespace

C3dFile ParseC3d(std::string_view bytes, const std::string& name_for_errors) {
  try {
    return Reader(bytes, name_for_errors).Read();
  } catch (const NeedBytes& n) {
    throw NeedBytesAtEnd(name_for_errors, n);
  }
}

C3dFile ReadC3d(const std::filesystem::path& path) {
  // A large file that is no C3D (a disk image of zeros) is refused on its header, before
  // its gigabytes are read.
  const std::string head = ReadFileHead(path, kBlock);
  if (head.size() < kBlock || static_cast<uint8_t>(head[1]) != 0x50) return ParseC3d(head, path.string());
  return ParseC3d(ReadFile(path), path.string());
}

}  // namespace kinefit::io

// --- C3dReader ----------------------------------------------------------------------

namespace kinefit::io {

C3dReader::C3dReader(const std::filesystem::path& path) : file_(path.string()) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw ResourceError(file_ + ": cannot read the file: " + ec.message());
  // The parameters lie before the frames: parse the first bytes, and more when they
  // reach further (NeedBytes).
  std::size_t head = 1 << 16;
  for (;;) {
    const std::string bytes = ReadFileHead(path, head, std::numeric_limits<std::size_t>::max());
    try {
      header_ = Reader(bytes, file_, static_cast<std::size_t>(size), &layout_).Read();
      break;
    } catch (const NeedBytes& n) {
      if (bytes.size() >= size) throw NeedBytesAtEnd(file_, n);
      head = std::max(2 * head, n.need);
    }
  }
  in_ = std::fopen(file_.c_str(), "rb");
  if (in_ == nullptr) throw ResourceError(file_ + ": cannot open the file for reading");
}

C3dReader::~C3dReader() {
  if (in_ != nullptr) std::fclose(in_);
}

bool C3dReader::Next(C3dFile& rows, std::size_t max_frames) {
  const std::size_t n = std::min(max_frames, layout_.frames - next_);
  if (n == 0) return false;
  const auto np = static_cast<Eigen::Index>(layout_.points);
  rows.points_m.resize(static_cast<Eigen::Index>(n), 3 * np);
  rows.residuals.resize(static_cast<Eigen::Index>(n), np);
  rows.camera_masks.resize(static_cast<Eigen::Index>(n), np);
  if (layout_.frame_bytes == 0) {  // no points: nothing stored
    next_ += n;
    return true;
  }
  const std::size_t offset = layout_.data_begin + next_ * layout_.frame_bytes;
  buffer_.resize(n * layout_.frame_bytes);
  if (fseeko(in_, static_cast<off_t>(offset), SEEK_SET) != 0 || std::fread(buffer_.data(), 1, buffer_.size(), in_) != buffer_.size()) {
    throw InputError::AtByte(file_, static_cast<int64_t>(offset),
                             fmt::format("expected {} frames of {} bytes here, got fewer: the file changed or shrank "
                                         "since it was opened; read it again",
                                         n, layout_.frame_bytes));
  }
  const Bytes b(buffer_, layout_.processor, file_);
  for (std::size_t f = 0; f < n; ++f) DecodePoints(b, f * layout_.frame_bytes, layout_, static_cast<Eigen::Index>(f), rows);
  next_ += n;
  return true;
}

}  // namespace kinefit::io
