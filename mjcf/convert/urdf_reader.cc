#include "mjcf/convert/urdf_reader.h"

#include <tinyxml2.h>

#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "base/io/input_file.h"
#include "base/io/text_io.h"
#include "base/urdf/urdfdom_log.h"
#include "mjcf/convert/error.h"

namespace armenv::convert {

namespace {

// (text) => the text with surrounding blanks removed
std::string Trim(const std::string& text) {
  size_t begin = text.find_first_not_of(" \t\r\n");
  if (begin == std::string::npos) return "";
  size_t end = text.find_last_not_of(" \t\r\n");
  return text.substr(begin, end - begin + 1);
}

// (robot XML text) => urdfdom's model, or null; (errors, warnings) => what it logged
urdf::ModelInterfaceSharedPtr ParseWithUrdfdom(const std::string& robot_xml,
                                               std::vector<std::string>* errors,
                                               std::vector<std::string>* warnings) {
  // base/urdf's capture: the one swap of console_bridge's process-wide handler, one mutex
  std::vector<std::string> logged_errors, logged_warnings;
  urdf::ModelInterfaceSharedPtr model =
      urdf_io::ParseUrdfCapturingLog(robot_xml, &logged_errors, &logged_warnings);
  for (auto& e : logged_errors) errors->push_back(Trim(e));
  for (auto& w : logged_warnings) warnings->push_back(Trim(w));
  return model;
}

// (xacro-looking value) => true when it holds an unexpanded xacro expression
bool HasXacroExpression(const char* value) {
  std::string_view v(value ? value : "");
  return v.find("${") != std::string_view::npos || v.find("$(") != std::string_view::npos;
}

// walk every element below `e`: reject xacro, remember where tags are
void IndexElements(const tinyxml2::XMLElement* e, const std::string& source, UrdfLineIndex* index) {
  for (; e; e = e->NextSiblingElement()) {
    const std::string tag = e->Name();
    index->first_tag_lines.emplace(tag, e->GetLineNum());
    // xacro macros, properties and expressions must be expanded before conversion
    if (tag.rfind("xacro:", 0) == 0) {
      throw ConvertError(source, e->GetLineNum(), "<" + tag + ">",
                         "unexpanded xacro element; run xacro on the file first");
    }
    for (const tinyxml2::XMLAttribute* a = e->FirstAttribute(); a; a = a->Next()) {
      if (HasXacroExpression(a->Value())) {
        throw ConvertError(source, e->GetLineNum(), "<" + tag + "> attribute '" + a->Name() + "'",
                           "unexpanded xacro expression '" + std::string(a->Value()) +
                               "'; run xacro on the file first");
      }
    }
    IndexElements(e->FirstChildElement(), source, index);
  }
}

// (the <robot> element) => line index of its links and joints
void IndexRobot(const tinyxml2::XMLElement* robot, const std::string& source,
                UrdfLineIndex* index) {
  index->robot_line = robot->GetLineNum();
  for (const auto* e = robot->FirstChildElement(); e; e = e->NextSiblingElement()) {
    const char* name = e->Attribute("name");
    if (!name) continue;
    const std::string tag = e->Name();
    if (tag == "link") {
      index->link_lines.emplace(name, e->GetLineNum());
      index->link_order.push_back(name);
      auto& visuals = index->visual_lines[name];
      auto& collisions = index->collision_lines[name];
      for (const auto* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
        const std::string child_tag = c->Name();
        if (child_tag == "visual") visuals.push_back(c->GetLineNum());
        if (child_tag == "collision") collisions.push_back(c->GetLineNum());
      }
    } else if (tag == "joint") {
      index->joint_lines.emplace(name, e->GetLineNum());
      index->joint_order.push_back(name);
      const auto* dyn = e->FirstChildElement("dynamics");
      if (const char* a = dyn ? dyn->Attribute("armature") : nullptr) {
        double v = 0;
        if (!ParseDouble(a, &v) || !std::isfinite(v) || v < 0) {
          throw ConvertError(source, dyn->GetLineNum(),
                             "joint '" + std::string(name) + "' <dynamics> armature",
                             "'" + std::string(a) + "' is not a finite number >= 0");
        }
        index->joint_armature[name] = v;
      }
    }
  }
}

// (urdfdom error text, index) => the line of the joint/link/element the text names, or 0
int LocateMessage(const std::string& text, const UrdfLineIndex& index) {
  // candidates: words inside [...] or '...'
  std::vector<std::string> names;
  for (size_t i = 0; i < text.size(); ++i) {
    char close = text[i] == '[' ? ']' : text[i] == '\'' ? '\'' : 0;
    if (!close) continue;
    size_t end = text.find(close, i + 1);
    if (end == std::string::npos) break;
    names.push_back(text.substr(i + 1, end - i - 1));
    i = end;
  }
  for (const auto& n : names) {
    if (int line = index.JointLine(n)) return line;
    if (int line = index.LinkLine(n)) return line;
  }
  for (const auto& n : names) {
    auto it = index.first_tag_lines.find(n);
    if (it != index.first_tag_lines.end()) return it->second;
  }
  return 0;
}

}  // namespace

int UrdfLineIndex::LinkLine(const std::string& name) const {
  auto it = link_lines.find(name);
  return it == link_lines.end() ? 0 : it->second;
}

int UrdfLineIndex::JointLine(const std::string& name) const {
  auto it = joint_lines.find(name);
  return it == joint_lines.end() ? 0 : it->second;
}

ParsedUrdf ReadUrdfString(const std::string& text, const std::string& source,
                          const std::string& directory) {
  ParsedUrdf parsed;
  parsed.source = source;
  parsed.directory = directory;

  // well-formed XML first: tinyxml2 knows the line of the problem
  tinyxml2::XMLDocument doc;
  if (doc.Parse(text.data(), text.size()) != tinyxml2::XML_SUCCESS) {
    // tinyxml2's text is "Error=NAME ErrorID=N (0xN) Line number=N: detail"; keep the detail
    std::string detail = doc.ErrorStr() ? doc.ErrorStr() : "";
    if (size_t at = detail.find("Line number="); at != std::string::npos) {
      size_t colon = detail.find(": ", at);
      detail = colon == std::string::npos ? "" : detail.substr(colon + 2);
    }
    throw ConvertError(source, doc.ErrorLineNum(), "",
                       std::string("not well-formed XML (") + doc.ErrorName() + ")" +
                           (detail.empty() ? std::string() : ": " + detail));
  }
  const tinyxml2::XMLElement* root = doc.RootElement();
  if (!root) throw ConvertError(source, 0, "", "no XML element in the file");

  // the robot element: the root, or the one robot inside a <urdf> wrapper (the form
  // ROS joint_state_publisher's test files use)
  const tinyxml2::XMLElement* robot = root;
  std::string robot_xml;
  if (std::string(root->Name()) == "urdf") {
    robot = root->FirstChildElement("robot");
    if (!robot) {
      throw ConvertError(source, root->GetLineNum(), "<urdf>", "holds no <robot> element");
    }
    if (robot->NextSiblingElement("robot")) {
      throw ConvertError(source, robot->NextSiblingElement("robot")->GetLineNum(), "<urdf>",
                         "holds more than one <robot> element");
    }
    tinyxml2::XMLPrinter printer;
    robot->Accept(&printer);
    robot_xml = printer.CStr();
  } else if (std::string(root->Name()) != "robot") {
    throw ConvertError(source, root->GetLineNum(), "<" + std::string(root->Name()) + ">",
                       "the root element must be <robot>");
  } else {
    robot_xml = text;
  }

  // index lines, rejecting unexpanded xacro on the way
  IndexElements(root, source, &parsed.lines);
  IndexRobot(robot, source, &parsed.lines);

  // urdfdom: any logged error is a failure, quoted
  std::vector<std::string> errors;
  parsed.model = ParseWithUrdfdom(robot_xml, &errors, &parsed.warnings);
  if (!errors.empty()) {
    std::string message = "urdfdom: " + errors.front();
    if (errors.size() > 1) {
      message += " (and " + std::to_string(errors.size() - 1) + " more: " + errors[1] +
                 (errors.size() > 2 ? " ...)" : ")");
    }
    throw ConvertError(source, LocateMessage(errors.front(), parsed.lines), "", message);
  }
  if (!parsed.model) {
    throw ConvertError(source, parsed.lines.robot_line, "<robot>",
                       "urdfdom returned no model and logged no reason");
  }
  return parsed;
}

ParsedUrdf ReadUrdfFile(const std::string& path) {
  // read the whole file: a regular file within the input limit
  std::string text;
  if (std::string e = ReadInputFile(path, &text); !e.empty()) throw ConvertError(path, 0, "", e);
  // relative meshes are resolved against the file's folder
  std::error_code ec;
  std::filesystem::path absolute = std::filesystem::absolute(path, ec);
  std::string directory =
      ec ? std::string(".") : absolute.parent_path().lexically_normal().string();
  return ReadUrdfString(text, path, directory);
}

}  // namespace armenv::convert
