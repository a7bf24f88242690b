#include "kinefit/opensim/xml.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "kinefit/common/error.h"
#include "kinefit/common/text.h"

namespace kinefit::opensim::internal {

namespace {

std::vector<std::size_t> LineStarts(std::string_view text) {
  std::vector<std::size_t> starts{0};
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\n') starts.push_back(i + 1);
  }
  return starts;
}

}  // namespace

XmlFile::XmlFile(std::string text, std::string file, unsigned parse_options)
    : text_(std::move(text)), file_(std::move(file)) {
  line_starts_ = LineStarts(text_);
  // In place: the text is ours and outlives the document (a 1 MB model is not copied again).
  const pugi::xml_parse_result result = doc_.load_buffer_inplace(text_.data(), text_.size(), parse_options);
  if (!result) {
    const auto offset = static_cast<std::size_t>(std::max<std::ptrdiff_t>(result.offset, 0));
    const auto line = std::upper_bound(line_starts_.begin(), line_starts_.end(), offset) - line_starts_.begin();
    throw InputError::AtLine(file_, line,
                             std::string("malformed XML: ") + result.description() +
                                 "; expected a well-formed OpenSim document (check the tags near this line)");
  }
  pugi::xml_node root = doc_.document_element();
  if (std::string_view(root.name()) == "OpenSimDocument") {
    if (auto v = root.attribute("Version")) {
      const auto parsed = ParseDouble(v.value());
      if (!parsed) Fail(root, std::string("Version=\"") + v.value() + "\" is not a number; expected e.g. 40000");
      version_ = static_cast<int>(*parsed);
    }
    for (pugi::xml_node child : root.children()) {
      if (child.type() == pugi::node_element) {
        object_ = child;
        break;
      }
    }
  } else {
    object_ = root;  // OpenSim also reads a bare object without the document wrapper
  }
  if (!object_) Fail(root, "the document holds no object; expected e.g. <Model> or <InverseKinematicsTool>");
}

int XmlFile::Line(const pugi::xml_node& node) const {
  const std::ptrdiff_t offset = node.offset_debug();
  if (offset < 0) return 0;
  return static_cast<int>(
      std::upper_bound(line_starts_.begin(), line_starts_.end(), static_cast<std::size_t>(offset)) -
      line_starts_.begin());
}

std::string XmlFile::Where(const pugi::xml_node& node) const { return file_ + ":" + std::to_string(Line(node)); }

void XmlFile::Fail(const pugi::xml_node& node, const std::string& message) const {
  throw InputError::AtLine(file_, Line(node), message);
}

std::string XmlFile::Text(const pugi::xml_node& node) {
  std::string out;
  for (pugi::xml_node child : node.children()) {
    if (child.type() == pugi::node_pcdata || child.type() == pugi::node_cdata) out += child.value();
  }
  return std::string(Trim(out));
}

std::vector<double> XmlFile::Numbers(const pugi::xml_node& node, int count) const {
  std::vector<double> values;
  const std::string text = Text(node);
  for (std::string_view token : SplitAny(text, " \t\r\n")) {
    const auto v = ParseDouble(token);
    if (!v || !std::isfinite(*v)) {
      Fail(node, "<" + std::string(node.name()) + ">: '" + std::string(token) + "' is not a finite number");
    }
    values.push_back(*v);
  }
  if (count >= 0 && values.size() != static_cast<std::size_t>(count)) {
    Fail(node, "<" + std::string(node.name()) + ">: expected " + std::to_string(count) + " number(s), found " +
                   std::to_string(values.size()));
  }
  return values;
}

Vec3 XmlFile::Vector3(const pugi::xml_node& node) const {
  const auto v = Numbers(node, 3);
  return {v[0], v[1], v[2]};
}

bool XmlFile::Bool(const pugi::xml_node& node) const {
  std::string t = Text(node);
  // OpenSim (SimTK::String::tryConvertToBool) ignores case.
  std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return std::tolower(c); });
  if (t == "true" || t == "1") return true;
  if (t == "false" || t == "0") return false;
  Fail(node, "<" + std::string(node.name()) + ">: '" + t + "' is not a flag; expected true or false");
}

std::optional<double> XmlFile::NumberOf(const pugi::xml_node& parent, const char* name) const {
  pugi::xml_node n = parent.child(name);
  if (!n || Text(n).empty()) return std::nullopt;
  return Number(n);
}

std::optional<bool> XmlFile::BoolOf(const pugi::xml_node& parent, const char* name) const {
  pugi::xml_node n = parent.child(name);
  if (!n || Text(n).empty()) return std::nullopt;
  return Bool(n);
}

std::optional<Vec3> XmlFile::Vector3Of(const pugi::xml_node& parent, const char* name) const {
  pugi::xml_node n = parent.child(name);
  if (!n || Text(n).empty()) return std::nullopt;
  return Vector3(n);
}

std::vector<std::string> Words(const pugi::xml_node& node) {
  std::vector<std::string> out;
  const std::string text = XmlFile::Text(node);
  for (std::string_view w : SplitAny(text, " \t\r\n")) out.emplace_back(w);
  return out;
}

}  // namespace kinefit::opensim::internal
