#include "kinefit/opensim/ik_setup.h"

#include <functional>
#include <map>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/common/text.h"
#include "kinefit/opensim/xml.h"

namespace kinefit::opensim {

namespace {

using internal::XmlFile;
using pugi::xml_node;
using Fields = std::map<std::string, std::function<void(const xml_node&)>, std::less<>>;

// Calls the handler of each element child; any other element is an error.
void ForEachField(const XmlFile& xml, const xml_node& parent, const Fields& fields) {
  for (xml_node n : parent.children()) {
    if (n.type() != pugi::node_element) continue;
    auto it = fields.find(std::string_view(n.name()));
    if (it == fields.end()) {
      std::vector<std::string> known;
      for (const auto& [k, unused] : fields) known.push_back(k);
      const auto close = CloseMatches(n.name(), known);
      xml.Fail(n, "<" + std::string(parent.name()) + "> has no field <" + n.name() + ">" +
                      (close.empty() ? "; expected one of: " + Join(known) : "; did you mean <" + close[0] + ">?"));
    }
    it->second(n);
  }
}

// OpenSim resolves a setup's relative paths against the setup's folder (it changes
// into it while running); "Unassigned" and empty mean not given.
std::filesystem::path PathField(const xml_node& n, const std::filesystem::path& dir) {
  const std::string text = XmlFile::Text(n);
  if (text.empty() || text == "Unassigned") return {};
  const std::filesystem::path p(text);
  auto resolved = (p.is_absolute() ? p : dir / p).lexically_normal();
  if (resolved.filename().empty() && resolved.has_parent_path()) resolved = resolved.parent_path();  // "./"
  return resolved;
}

std::filesystem::path FolderOf(const std::string& path) {
  const auto parent = std::filesystem::path(path).parent_path();
  return parent.empty() ? std::filesystem::path(".") : parent;
}

void ReadTimeRange(const XmlFile& xml, const xml_node& n, double& begin, double& end) {
  if (XmlFile::Text(n).empty()) return;
  const auto t = xml.Numbers(n, 2);
  if (!(t[0] <= t[1])) xml.Fail(n, "<time_range>: the start time exceeds the end time");
  begin = t[0];
  end = t[1];
}

// The root tool element, checked against what the caller reads.
xml_node Tool(const XmlFile& xml, std::string_view tag) {
  const xml_node tool = xml.object();
  if (std::string_view(tool.name()) != tag) {
    xml.Fail(tool, "<" + std::string(tool.name()) + "> is not an " + std::string(tag) + " setup; expected <" +
                       std::string(tag) + ">");
  }
  return tool;
}

// Fields every OpenSim Tool has that do not change IK.
void IgnoreToolFields(Fields& f) {
  for (const char* name : {"input_directory", "defaults"}) f[name] = [](const xml_node&) {};
}

CoordinateValueType ReadValueType(const XmlFile& xml, const xml_node& n) {
  const std::string v = XmlFile::Text(n);
  if (v == "default_value") return CoordinateValueType::kDefaultValue;
  if (v == "manual_value") return CoordinateValueType::kManualValue;
  if (v == "from_file") return CoordinateValueType::kFromFile;
  xml.Fail(n, "<value_type> '" + v + "': expected default_value, manual_value or from_file");
}

IkMarkerTask ReadMarkerTask(const XmlFile& xml, const xml_node& t) {
  IkMarkerTask task{t.attribute("name").value(), true, 1.0, xml.Line(t)};
  ForEachField(xml, t, {{"apply", [&](auto& n) { task.apply = xml.Bool(n); }},
                        {"weight", [&](auto& n) { task.weight = xml.Number(n); }}});
  return task;
}

IkCoordinateTask ReadCoordinateTask(const XmlFile& xml, const xml_node& t) {
  IkCoordinateTask task;
  task.name = t.attribute("name").value();
  task.line = xml.Line(t);
  ForEachField(xml, t,
               {{"apply", [&](auto& n) { task.apply = xml.Bool(n); }},
                {"weight", [&](auto& n) { task.weight = xml.Number(n); }},
                {"value", [&](auto& n) { task.value = xml.Number(n); }},
                {"value_type", [&](auto& n) { task.value_type = ReadValueType(xml, n); }}});
  return task;
}

void ReadIkTask(const XmlFile& xml, const xml_node& t, IkSetup& setup) {
  const std::string_view tag = t.name();
  if (std::string_view(t.attribute("name").value()).empty()) {
    xml.Fail(t, "<" + std::string(tag) + "> has no name; expected the marker or coordinate it weighs");
  }
  if (tag == "IKMarkerTask") {
    setup.marker_tasks.push_back(ReadMarkerTask(xml, t));
  } else if (tag == "IKCoordinateTask") {
    setup.coordinate_tasks.push_back(ReadCoordinateTask(xml, t));
  } else {
    xml.Fail(t, "<" + std::string(tag) + "> is not an IK task; expected IKMarkerTask or IKCoordinateTask");
  }
}

using ObjectReader = std::function<void(const XmlFile&, const xml_node&)>;

// A set's <objects> (each read by `read`) and its <groups> (unused). OpenSim also lets a
// set live in a file of its own, <IKTaskSet file="tasks.xml"/> (relative to the setup).
void ForEachObject(const XmlFile& xml, const xml_node& set, const std::filesystem::path& dir,
                   const ObjectReader& read) {
  if (const auto file = set.attribute("file"); file && *file.value()) {
    const std::filesystem::path p = std::filesystem::path(file.value()).is_absolute() ? file.value() : dir / file.value();
    if (!std::filesystem::exists(p)) {
      xml.Fail(set, "<" + std::string(set.name()) + " file=\"" + file.value() + "\">: " + p.string() +
                        " does not exist; give the path relative to the setup's folder");
    }
    const XmlFile external(ReadFile(p), p.string());
    if (std::string_view(external.object().name()) != set.name()) {
      external.Fail(external.object(), "expected <" + std::string(set.name()) + ">, found <" +
                                           external.object().name() + ">");
    }
    ForEachObject(external, external.object(), dir, read);
    return;
  }
  ForEachField(xml, set, {{"objects", [&](const xml_node& objects) {
                             for (xml_node n : objects.children()) {
                               if (n.type() == pugi::node_element) read(xml, n);
                             }
                           }},
                          {"groups", [](const xml_node&) {}}});
}

OrientationWeight ReadOrientationWeight(const XmlFile& xml, const xml_node& w) {
  if (std::string_view(w.name()) != "OrientationWeight") {
    xml.Fail(w, "<" + std::string(w.name()) + "> is not an orientation weight; expected OrientationWeight");
  }
  OrientationWeight ow{w.attribute("name").value(), 1.0, xml.Line(w)};
  ForEachField(xml, w, {{"weight", [&](auto& n) { ow.weight = xml.Number(n); }}});
  return ow;
}

// The fields of InverseKinematicsToolBase, read into `s`; records every field's line.
Fields ToolFields(const XmlFile& xml, const xml_node& tool, const std::filesystem::path& dir, IkToolSetup& s) {
  s.file = xml.file();
  s.name = tool.attribute("name").value();
  s.results_directory = dir;
  for (xml_node n : tool.children()) {
    if (n.type() == pugi::node_element) s.lines[n.name()] = xml.Line(n);
  }
  Fields f = {
      {"model_file", [&, dir](auto& n) { s.model_file = PathField(n, dir); }},
      {"output_motion_file", [&, dir](auto& n) { s.output_motion_file = PathField(n, dir); }},
      {"results_directory", [&, dir](auto& n) { if (auto p = PathField(n, dir); !p.empty()) s.results_directory = p; }},
      {"time_range", [&](auto& n) { ReadTimeRange(xml, n, s.t_begin_s, s.t_end_s); }},
      {"accuracy", [&](const xml_node& n) {
         s.accuracy = xml.Number(n);
         if (!(s.accuracy > 0)) xml.Fail(n, "<accuracy> must be positive, e.g. 1e-5");
       }},
      {"constraint_weight", [&](const xml_node& n) {
         const std::string t = XmlFile::Text(n);  // OpenSim writes Inf for "exact"
         s.constraint_weight = (t == "Inf" || t == "inf" || t == "Infinity") ? std::numeric_limits<double>::infinity()
                                                                              : xml.Number(n);
       }},
      {"report_errors", [&](auto& n) { s.report_errors = xml.Bool(n); }},
  };
  IgnoreToolFields(f);
  return f;
}

}  // namespace

IkSetup ParseIkSetup(std::string text, const std::string& path) {
  const XmlFile xml(std::move(text), path);
  const xml_node tool = Tool(xml, "InverseKinematicsTool");
  const auto dir = FolderOf(path);
  IkSetup s;
  Fields f = ToolFields(xml, tool, dir, s);
  f["marker_file"] = [&](auto& n) { s.marker_file = PathField(n, dir); };
  f["coordinate_file"] = [&](auto& n) { s.coordinate_file = PathField(n, dir); };
  f["report_marker_locations"] = [&](auto& n) { s.report_marker_locations = xml.Bool(n); };
  std::string task_file = path;  // where the tasks are written (the setup or its task file)
  f["IKTaskSet"] = [&](auto& n) {
    ForEachObject(xml, n, dir, [&](const XmlFile& in, const xml_node& t) {
      task_file = in.file();
      ReadIkTask(in, t, s);
    });
  };
  ForEachField(xml, tool, f);
  for (const auto& t : s.coordinate_tasks) {
    // OpenSim fails on such a task when it runs; say so while reading.
    if (t.apply && t.value_type == CoordinateValueType::kFromFile && s.coordinate_file.empty()) {
      throw InputError::AtLine(task_file, t.line,
                               "IKCoordinateTask '" + t.name +
                                   "' takes its value from_file but the setup gives no <coordinate_file>; give one "
                                   "or use default_value / manual_value");
    }
  }
  return s;
}

IkSetup ReadIkSetup(const std::string& path) { return ParseIkSetup(ReadFile(path), path); }

ImuIkSetup ParseImuIkSetup(std::string text, const std::string& path) {
  const XmlFile xml(std::move(text), path);
  const xml_node tool = Tool(xml, "IMUInverseKinematicsTool");
  const auto dir = FolderOf(path);
  ImuIkSetup s;
  Fields f = ToolFields(xml, tool, dir, s);
  f["orientations_file"] = [&](auto& n) { s.orientations_file = PathField(n, dir); };
  f["sensor_to_opensim_rotations"] = [&](auto& n) { s.sensor_to_opensim_rotations = xml.Vector3(n); };
  f["OrientationWeightSet"] = [&](const xml_node& set) {
    ForEachObject(xml, set, dir, [&](const XmlFile& in, const xml_node& w) {
      s.orientation_weights.push_back(ReadOrientationWeight(in, w));
    });
  };
  ForEachField(xml, tool, f);
  return s;
}

ImuIkSetup ReadImuIkSetup(const std::string& path) { return ParseImuIkSetup(ReadFile(path), path); }

ImuPlacerSetup ParseImuPlacerSetup(std::string text, const std::string& path) {
  const XmlFile xml(std::move(text), path);
  const xml_node tool = Tool(xml, "IMUPlacer");
  const auto dir = FolderOf(path);
  ImuPlacerSetup s;
  s.file = path;
  s.name = tool.attribute("name").value();
  Fields f = {
      {"model_file", [&](auto& n) { s.model_file = PathField(n, dir); }},
      {"orientation_file_for_calibration", [&](auto& n) { s.orientation_file_for_calibration = PathField(n, dir); }},
      {"output_model_file", [&](auto& n) { s.output_model_file = PathField(n, dir); }},
      {"sensor_to_opensim_rotations", [&](auto& n) { s.sensor_to_opensim_rotations = xml.Vector3(n); }},
      {"base_imu_label", [&](auto& n) { s.base_imu_label = XmlFile::Text(n); }},
      {"base_heading_axis", [&](const xml_node& n) {
         s.base_heading_axis = XmlFile::Text(n);
         static const std::vector<std::string> kAxes = {"", "x", "-x", "y", "-y", "z", "-z"};
         if (std::find(kAxes.begin(), kAxes.end(), s.base_heading_axis) == kAxes.end()) {
           xml.Fail(n, "<base_heading_axis> '" + s.base_heading_axis + "': expected x, -x, y, -y, z, -z or empty");
         }
       }},
  };
  IgnoreToolFields(f);
  ForEachField(xml, tool, f);
  return s;
}

ImuPlacerSetup ReadImuPlacerSetup(const std::string& path) { return ParseImuPlacerSetup(ReadFile(path), path); }

}  // namespace kinefit::opensim
