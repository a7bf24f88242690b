#include "kinefit/opensim/imu_frames.h"

#include <fmt/format.h>

#include <sstream>

#include "kinefit/common/error.h"
#include "kinefit/math/so3.h"
#include "kinefit/opensim/xml.h"

namespace kinefit::opensim {

namespace {

using internal::XmlFile;
using pugi::xml_node;

std::string Vec3Text(const Vec3& v) { return fmt::format("{:.17g} {:.17g} {:.17g}", v.x(), v.y(), v.z()); }

void SetChildText(xml_node parent, const char* name, const std::string& text) {
  xml_node n = parent.child(name) ? parent.child(name) : parent.append_child(name);
  n.text().set(text.c_str());
}

xml_node FindElement(const xml_node& root, const char* tag, const std::string& name) {
  return root.find_node([&](const xml_node& n) {
    return std::string_view(n.name()) == tag && name == n.attribute("name").value();
  });
}

xml_node FindBody(const XmlFile& xml, const xml_node& model, const std::string& imu) {
  const auto at = imu.rfind("_imu");
  if (at == std::string::npos || at == 0) {
    xml.Fail(model, "IMU '" + imu + "': OpenSense names IMUs <body>_imu; expected e.g. pelvis_imu");
  }
  const std::string body = imu.substr(0, at);
  xml_node b = FindElement(model.child("BodySet"), "Body", body);
  if (!b) xml.Fail(model.child("BodySet"), "IMU '" + imu + "': the model has no body '" + body + "'");
  return b;
}

void AddFrame(const XmlFile& xml, xml_node body, const ImuPlacement& p) {
  xml_node components = body.child("components") ? body.child("components") : body.append_child("components");
  xml_node f = components.append_child("PhysicalOffsetFrame");
  f.append_attribute("name").set_value(p.imu.c_str());
  SetChildText(f, "socket_parent", "..");
  // IMUPlacer puts a new IMU at the body's mass centre.
  SetChildText(f, "translation", Vec3Text(xml.Vector3Of(body, "mass_center").value_or(Vec3::Zero())));
  SetChildText(f, "orientation", Vec3Text(Bryant123FromMatrix(p.R_body_imu)));
}

}  // namespace

std::string PlaceImuFrames(const std::string& osim_text, const std::string& name_for_errors,
                           const std::vector<ImuPlacement>& placements) {
  XmlFile xml(osim_text, name_for_errors, pugi::parse_default | pugi::parse_comments | pugi::parse_declaration);
  xml_node model = xml.object();
  if (std::string_view(model.name()) != "Model") xml.Fail(model, "expected an OpenSim <Model>");
  for (const ImuPlacement& p : placements) {
    const xml_node body = FindBody(xml, model, p.imu);
    if (xml_node existing = FindElement(model, "PhysicalOffsetFrame", p.imu)) {
      // Orientation offsets are body-fixed X-Y-Z angles, as the reader reads them.
      SetChildText(existing, "orientation", Vec3Text(Bryant123FromMatrix(p.R_body_imu)));
    } else {
      AddFrame(xml, body, p);
    }
  }
  std::ostringstream out;
  xml.doc().save(out, "\t", pugi::format_default, pugi::encoding_utf8);
  return out.str();
}

}  // namespace kinefit::opensim
