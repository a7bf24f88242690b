#include "kinefit/opensim/ik_setup.h"

#include <cmath>
#include <cstdio>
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
using Handler = std::function<void(const xml_node&)>;
using Fields = std::map<std::string, Handler, std::less<>>;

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

// A setup file: its document, its tool element (checked to be `tag`) and its folder, with
// handlers that store a field into a setup.
struct SetupDocument {
  SetupDocument(std::string text, const std::string& path, std::string_view tag)
      : xml(std::move(text), path), tool(Tool(xml, tag)), dir(FolderOf(path)) {}

  Handler Path(std::filesystem::path& to) const {
    return [&to, this](const xml_node& n) { to = PathField(n, dir); };
  }
  Handler Flag(bool& to) const {
    return [&to, this](const xml_node& n) { to = xml.Bool(n); };
  }
  Handler Vector(Vec3& to) const {
    return [&to, this](const xml_node& n) { to = xml.Vector3(n); };
  }
  Handler Word(std::string& to) const {
    return [&to](const xml_node& n) { to = XmlFile::Text(n); };
  }
  // Every field of `fields` and the fields every OpenSim Tool has that do not change IK.
  void Read(Fields fields) const {
    for (const char* name : {"input_directory", "defaults"}) fields[name] = [](const xml_node&) {};
    ForEachField(xml, tool, fields);
  }

  XmlFile xml;
  xml_node tool;
  std::filesystem::path dir;
};

// The fields of InverseKinematicsToolBase, read into `s`; records every field's line.
Fields ToolFields(const SetupDocument& d, IkToolSetup& s) {
  s.file = d.xml.file();
  s.name = d.tool.attribute("name").value();
  s.results_directory = d.dir;
  for (xml_node n : d.tool.children()) {
    if (n.type() == pugi::node_element) s.lines[n.name()] = d.xml.Line(n);
  }
  const XmlFile& xml = d.xml;
  return {
      {"model_file", d.Path(s.model_file)},
      {"output_motion_file", d.Path(s.output_motion_file)},
      {"results_directory", [&d, &s](auto& n) { if (auto p = PathField(n, d.dir); !p.empty()) s.results_directory = p; }},
      {"time_range", [&xml, &s](auto& n) { ReadTimeRange(xml, n, s.t_begin_s, s.t_end_s); }},
      {"accuracy", [&xml, &s](const xml_node& n) {
         s.accuracy = xml.Number(n);
         if (!(s.accuracy > 0)) xml.Fail(n, "<accuracy> must be positive, e.g. 1e-5");
       }},
      {"constraint_weight", [&xml, &s](const xml_node& n) {
         const std::string t = XmlFile::Text(n);  // OpenSim writes Inf for "exact"
         s.constraint_weight = (t == "Inf" || t == "inf" || t == "Infinity") ? std::numeric_limits<double>::infinity()
                                                                              : xml.Number(n);
       }},
      {"report_errors", d.Flag(s.report_errors)},
  };
}

// OpenSim fails on an applied from_file task without a coordinate file when it runs;
// say so while reading.
void CheckFromFileTasks(const IkSetup& s, const std::string& task_file) {
  for (const auto& t : s.coordinate_tasks) {
    if (t.apply && t.value_type == CoordinateValueType::kFromFile && s.coordinate_file.empty()) {
      throw InputError::AtLine(task_file, t.line,
                               "IKCoordinateTask '" + t.name +
                                   "' takes its value from_file but the setup gives no <coordinate_file>; give one "
                                   "or use default_value / manual_value");
    }
  }
}

}  // namespace

IkSetup ParseIkSetup(std::string text, const std::string& path) {
  const SetupDocument d(std::move(text), path, "InverseKinematicsTool");
  IkSetup s;
  Fields f = ToolFields(d, s);
  f["marker_file"] = d.Path(s.marker_file);
  f["coordinate_file"] = d.Path(s.coordinate_file);
  f["report_marker_locations"] = d.Flag(s.report_marker_locations);
  std::string task_file = path;  // where the tasks are written (the setup or its task file)
  f["IKTaskSet"] = [&](auto& n) {
    ForEachObject(d.xml, n, d.dir, [&](const XmlFile& in, const xml_node& t) {
      task_file = in.file();
      ReadIkTask(in, t, s);
    });
  };
  d.Read(std::move(f));
  CheckFromFileTasks(s, task_file);
  return s;
}

IkSetup ReadIkSetup(const std::string& path) { return ParseIkSetup(ReadFile(path), path); }

ImuIkSetup ParseImuIkSetup(std::string text, const std::string& path) {
  const SetupDocument d(std::move(text), path, "IMUInverseKinematicsTool");
  ImuIkSetup s;
  Fields f = ToolFields(d, s);
  f["orientations_file"] = d.Path(s.orientations_file);
  f["sensor_to_opensim_rotations"] = d.Vector(s.sensor_to_opensim_rotations);
  f["OrientationWeightSet"] = [&](const xml_node& set) {
    ForEachObject(d.xml, set, d.dir, [&](const XmlFile& in, const xml_node& w) {
      s.orientation_weights.push_back(ReadOrientationWeight(in, w));
    });
  };
  d.Read(std::move(f));
  return s;
}

ImuIkSetup ReadImuIkSetup(const std::string& path) { return ParseImuIkSetup(ReadFile(path), path); }

ImuPlacerSetup ParseImuPlacerSetup(std::string text, const std::string& path) {
  const SetupDocument d(std::move(text), path, "IMUPlacer");
  ImuPlacerSetup s;
  s.file = path;
  s.name = d.tool.attribute("name").value();
  d.Read({
      {"model_file", d.Path(s.model_file)},
      {"orientation_file_for_calibration", d.Path(s.orientation_file_for_calibration)},
      {"output_model_file", d.Path(s.output_model_file)},
      {"sensor_to_opensim_rotations", d.Vector(s.sensor_to_opensim_rotations)},
      {"base_imu_label", d.Word(s.base_imu_label)},
      {"base_heading_axis", [&](const xml_node& n) {
         s.base_heading_axis = XmlFile::Text(n);
         static const std::vector<std::string> kAxes = {"", "x", "-x", "y", "-y", "z", "-z"};
         if (std::find(kAxes.begin(), kAxes.end(), s.base_heading_axis) == kAxes.end()) {
           d.xml.Fail(n, "<base_heading_axis> '" + s.base_heading_axis + "': expected x, -x, y, -y, z, -z or empty");
         }
       }},
  });
  return s;
}

ImuPlacerSetup ReadImuPlacerSetup(const std::string& path) { return ParseImuPlacerSetup(ReadFile(path), path); }

std::optional<std::string> ConstraintWeightNote(const IkToolSetup& setup, std::size_t num_couplers) {
  if (!std::isfinite(setup.constraint_weight) || num_couplers == 0) return std::nullopt;
  const auto line = setup.lines.find("constraint_weight");
  char weight[32];
  std::snprintf(weight, sizeof weight, "%g", setup.constraint_weight);
  return setup.file + ":" + (line != setup.lines.end() ? std::to_string(line->second) : "?") + ": <constraint_weight> " +
         weight + " is not modelled: kinefit holds the model's coordinate couplers (" + std::to_string(num_couplers) +
         ") exactly (OpenSim's result at an infinite weight), where OpenSim weighs them as a penalty, so coupled "
         "coordinates can differ from OpenSim's; give Inf to compare like with like";
}

}  // namespace kinefit::opensim
