// Internal: an OpenSim XML document held with its text, so that every element can be
// named by file and line in messages (pugixml reports byte offsets). Shared by the model
// and the setup readers; not part of the public API.
#pragma once

#include <pugixml.hpp>

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "kinefit/math/types.h"

namespace kinefit::opensim::internal {

class XmlFile {
 public:
  // Parses `text`; malformed XML throws InputError("FILE:LINE: ..."). Readers drop
  // comments; a writer that edits the document keeps them (pugi::parse_comments).
  XmlFile(std::string text, std::string file, unsigned parse_options = pugi::parse_default);
  XmlFile(const XmlFile&) = delete;
  XmlFile& operator=(const XmlFile&) = delete;

  const std::string& file() const { return file_; }
  const pugi::xml_document& doc() const { return doc_; }
  // The root <OpenSimDocument>'s Version (0 when absent) and its single object element.
  int version() const { return version_; }
  pugi::xml_node object() const { return object_; }

  int Line(const pugi::xml_node& node) const;
  std::string Where(const pugi::xml_node& node) const;  // "FILE:LINE"
  [[noreturn]] void Fail(const pugi::xml_node& node, const std::string& message) const;

  // Element text, trimmed (comments are not part of it).
  static std::string Text(const pugi::xml_node& node);
  // The numbers of an element's text; `count` (when ≥ 0) is the expected number.
  std::vector<double> Numbers(const pugi::xml_node& node, int count = -1) const;
  double Number(const pugi::xml_node& node) const { return Numbers(node, 1)[0]; }
  Vec3 Vector3(const pugi::xml_node& node) const;
  bool Bool(const pugi::xml_node& node) const;
  // Optional children: the value of <name> under `parent`, or nullopt when absent/empty.
  std::optional<double> NumberOf(const pugi::xml_node& parent, const char* name) const;
  std::optional<bool> BoolOf(const pugi::xml_node& parent, const char* name) const;
  std::optional<Vec3> Vector3Of(const pugi::xml_node& parent, const char* name) const;

 private:
  std::string text_, file_;
  std::vector<std::size_t> line_starts_;
  pugi::xml_document doc_;
  int version_ = 0;
  pugi::xml_node object_;
};

// Whitespace-separated words of an element's text ("knee_angle_r hip_flexion_r").
std::vector<std::string> Words(const pugi::xml_node& node);

}  // namespace kinefit::opensim::internal
