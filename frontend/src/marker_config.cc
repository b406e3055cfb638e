#include "monotag/frontend/marker_config.h"

#include <algorithm>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "monotag/core/alignment.h"
#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/json_fields.h"
#include "monotag/core/json_geometry.h"
#include "monotag/core/logging.h"
#include "monotag/frontend/marker_dictionary.h"

#include <set>
#include <spdlog/spdlog.h>

namespace monotag {
namespace fs = std::filesystem;
namespace {

// Printed markers: from a fingernail to a poster.
constexpr double kMinPlausibleSideM = 0.005;
constexpr double kMaxPlausibleSideM = 1.5;

nlohmann::json ParseJsonFile(const std::string& path) {
  try {
    return nlohmann::json::parse(ReadTextFile(path));
  } catch (const nlohmann::json::exception& error) {
    throw ConfigError("'" + path + "' is not valid JSON: " + error.what());
  }
}

// A whole number written in full (no sign other than '-', no trailing text), or nullopt.
std::optional<int64_t> WholeNumber(const std::string& text) {
  if (text.empty() || text.size() > 18) return std::nullopt;
  size_t used = 0;
  try {
    const long long value = std::stoll(text, &used);
    if (used != text.size()) return std::nullopt;
    return value;
  } catch (const std::logic_error&) {
    return std::nullopt;
  }
}

// [0, 1, "4-7"] -> {0, 1, 4, 5, 6, 7}. Every id and range is checked against the
// dictionary before a range is expanded.
std::vector<int> ParseIds(const nlohmann::json& json, const std::string& where, const std::string& dictionary,
                          int dictionary_size) {
  if (!json.is_array()) throw ConfigError(where + ": expected an array of ids or \"a-b\" ranges");
  const auto in_dictionary = [&](int64_t id, const std::string& as_written) {
    if (id < 0 || id >= dictionary_size)
      throw ConfigError(where + ": id " + as_written + " is not in " + dictionary + " (0.." +
                        std::to_string(dictionary_size - 1) + ")");
  };
  std::vector<int> ids;
  for (const auto& item : json) {
    if (item.is_number_integer()) {
      const bool fits = item.is_number_unsigned() ? item.get<uint64_t>() <= static_cast<uint64_t>(INT64_MAX) : true;
      const int64_t id = fits ? item.get<int64_t>() : -1;
      in_dictionary(id, item.dump());
      ids.push_back(static_cast<int>(id));
    } else if (item.is_string()) {
      const std::string text = item.get<std::string>();
      const size_t dash = text.find('-', 1);
      const std::optional<int64_t> first = dash == std::string::npos ? std::nullopt : WholeNumber(text.substr(0, dash));
      const std::optional<int64_t> last = dash == std::string::npos ? std::nullopt : WholeNumber(text.substr(dash + 1));
      if (!first || !last || *last < *first)
        throw ConfigError(where + ": bad id range '" + text + "' (expected \"a-b\" with a <= b)");
      in_dictionary(*first, std::to_string(*first));
      in_dictionary(*last, std::to_string(*last));
      for (int64_t id = *first; id <= *last; ++id) ids.push_back(static_cast<int>(id));
    } else {
      throw ConfigError(where + ": ids must be integers or \"a-b\" ranges");
    }
  }
  return ids;
}

// A marker's pose in its group from its four corners in the group frame (canonical order:
// top-left, top-right, bottom-right, bottom-left seen from the printed face): the rigid fit
// of the marker's own corners; corners that are not a square of `side_m` within 1 mm are
// refused, naming the largest misfit.
Rigid3d PoseFromCorners(const nlohmann::json& json, double side_m, const std::string& where) {
  const std::string field = where + ".object_points_m";
  if (!json.is_array() || json.size() != 4) throw ConfigError(field + ": expected 4 corners [x, y, z] in metres");
  std::vector<Eigen::Vector3d> corners;
  for (const auto& c : json) corners.push_back(Vector3FromJson(c, field));
  if (!(side_m > 0.0)) throw ConfigError(where + ": side_m must be positive");
  const double h = side_m / 2;
  const std::vector<Eigen::Vector3d> own = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
  const std::optional<Sim3d> fit = AlignUmeyama(own, corners, false);
  if (!fit) throw ConfigError(field + ": the corners are degenerate (collinear or repeated)");
  const Rigid3d group_from_marker(fit->rotation, fit->translation);
  double worst = 0.0;
  for (size_t k = 0; k < 4; ++k) worst = std::max(worst, (group_from_marker * own[k] - corners[k]).norm());
  if (worst > 1e-3)
    throw ConfigError(field + ": the corners are not a square of side " + std::to_string(side_m) +
                      " m in the canonical order (a corner is " + std::to_string(1000 * worst) + " mm off)");
  return group_from_marker;
}

RigidMarkerGroup ReadLayout(const std::string& path, const std::string& where) {
  if (!fs::is_regular_file(path)) throw IoError(where + ": layout file '" + path + "' does not exist");
  const nlohmann::json json = ParseJsonFile(path);
  RigidMarkerGroup group;
  JsonFields f(json, "'" + path + "'");
  std::string schema, dictionary;
  f.Get("schema", &schema);
  f.Get("name", &group.name);
  f.Get("dictionary", &dictionary);
  const nlohmann::json* markers = f.Child("markers");
  f.Finish();
  if (!markers || !markers->is_array() || markers->empty())
    throw ConfigError("'" + path + "': 'markers' must be a non-empty array");
  for (size_t i = 0; i < markers->size(); ++i) {
    const std::string mwhere = "'" + path + "' markers[" + std::to_string(i) + "]";
    JsonFields mf((*markers)[i], mwhere);
    LayoutMarker m;
    mf.Get("id", &m.id);
    mf.Get("side_m", &m.side_m);
    const nlohmann::json* pose = mf.Child("body_from_marker");
    if (!pose) pose = mf.Child("board_from_marker");
    const nlohmann::json* object_points = mf.Child("object_points_m");
    mf.Child("corners_body_m");  // informative, derived from the pose
    mf.Finish();
    if (pose && object_points) throw ConfigError(mwhere + ": give 'body_from_marker' or 'object_points_m', not both");
    if (!pose && !object_points) throw ConfigError(mwhere + ": needs 'body_from_marker' or 'object_points_m'");
    m.group_from_marker = pose ? PoseFromJson(*pose, mwhere) : PoseFromCorners(*object_points, m.side_m, mwhere);
    group.markers.push_back(m);
  }
  return group;
}

}  // namespace

MarkerRole MarkerConfig::RoleOf(int id) const {
  if (anchor_side_m.count(id)) return MarkerRole::kAnchor;
  for (const auto& b : boards)
    for (const auto& m : b.markers)
      if (m.id == id) return MarkerRole::kBoard;
  for (const auto& c : constellations)
    for (const auto& m : c.markers)
      if (m.id == id) return MarkerRole::kConstellation;
  return MarkerRole::kUndeclared;
}

std::optional<double> MarkerConfig::SideOf(int id) const {
  if (const auto it = anchor_side_m.find(id); it != anchor_side_m.end()) return it->second;
  for (const auto* groups : {&boards, &constellations})
    for (const auto& g : *groups)
      for (const auto& m : g.markers)
        if (m.id == id) return m.side_m;
  return std::nullopt;
}

MarkerConfig ParseMarkerConfig(const nlohmann::json& json, const std::string& base_dir, const std::string& origin) {
  MarkerConfig config;
  JsonFields f(json, origin);
  std::string schema;
  f.Get("schema", &schema);
  if (!schema.empty() && schema != "monotag.markers/1")
    throw ConfigError(origin + ": schema must be 'monotag.markers/1'");
  // No default: a wrong dictionary decodes nothing, or decodes the wrong markers.
  if (!json.contains("dictionary")) throw ConfigError(origin + ": needs a 'dictionary' (e.g. \"DICT_4X4_50\")");
  f.Get("dictionary", &config.dictionary);
  const int dictionary_size = MarkerDictionarySize(config.dictionary);  // throws for unknown names
  const nlohmann::json* anchors = f.Child("anchors");
  const nlohmann::json* boards = f.Child("boards");
  const nlohmann::json* constellations = f.Child("constellations");
  f.Finish();

  std::map<int, std::string> owner;  // id -> entry that declared it
  std::set<std::string> warned_sides;
  auto claim = [&](int id, double side_m, const std::string& where) {
    if (id < 0 || id >= dictionary_size)
      throw ConfigError(where + ": id " + std::to_string(id) + " is not in " + config.dictionary + " (0.." +
                        std::to_string(dictionary_size - 1) + ")");
    if (!(side_m > 0.0)) throw ConfigError(where + ": side_m must be positive (id " + std::to_string(id) + ")");
    const auto [it, inserted] = owner.emplace(id, where);
    if (!inserted) throw ConfigError(where + ": id " + std::to_string(id) + " is already declared by " + it->second);
    // Millimetres typed as metres scale the whole trajectory by 1000; images cannot tell
    // when every side is wrong by the same factor, so the number itself is checked.
    if ((side_m > kMaxPlausibleSideM || side_m < kMinPlausibleSideM) && warned_sides.insert(where).second)
      Log()->warn("{}: side_m {} m (id {}) is implausible for a printed marker ({} to {} m): sides are in metres, "
                  "a 48 mm marker is 0.048",
                  where, side_m, id, kMinPlausibleSideM, kMaxPlausibleSideM);
  };

  if (anchors) {
    if (!anchors->is_array()) throw ConfigError(origin + ".anchors: expected an array");
    for (size_t i = 0; i < anchors->size(); ++i) {
      const std::string where = origin + ".anchors[" + std::to_string(i) + "]";
      JsonFields af((*anchors)[i], where);
      double side_m = 0.0;
      af.Get("side_m", &side_m);
      const nlohmann::json* ids = af.Child("ids");
      af.Finish();
      if (!ids) throw ConfigError(where + ": needs 'ids'");
      for (int id : ParseIds(*ids, where + ".ids", config.dictionary, dictionary_size)) {
        claim(id, side_m, where);
        config.anchor_side_m[id] = side_m;
      }
    }
  }
  auto read_groups = [&](const nlohmann::json* list, const char* name, std::vector<RigidMarkerGroup>* out) {
    if (!list) return;
    if (!list->is_array()) throw ConfigError(origin + "." + name + ": expected an array");
    for (size_t i = 0; i < list->size(); ++i) {
      const std::string where = origin + "." + name + "[" + std::to_string(i) + "]";
      JsonFields gf((*list)[i], where);
      std::string group_name, layout;
      gf.Get("name", &group_name);
      gf.Get("layout", &layout);
      const nlohmann::json* ids = gf.Child("ids");
      gf.Finish();
      if (group_name.empty()) throw ConfigError(where + ": needs a 'name'");
      for (const auto* groups : {&config.boards, &config.constellations})
        for (const RigidMarkerGroup& g : *groups)
          if (g.name == group_name) throw ConfigError(where + ": the name '" + group_name + "' is used twice");
      if (layout.empty()) throw ConfigError(where + ": needs a 'layout' file");
      const fs::path layout_path = fs::path(layout).is_absolute() ? fs::path(layout) : fs::path(base_dir) / layout;
      RigidMarkerGroup group = ReadLayout(layout_path.string(), where);
      group.name = group_name;
      if (ids) {
        std::vector<int> declared = ParseIds(*ids, where + ".ids", config.dictionary, dictionary_size);
        std::vector<int> in_layout;
        for (const auto& m : group.markers) in_layout.push_back(m.id);
        std::sort(declared.begin(), declared.end());
        std::sort(in_layout.begin(), in_layout.end());
        if (declared != in_layout) throw ConfigError(where + ": 'ids' differ from the ids of its layout file");
      }
      for (const auto& m : group.markers) claim(m.id, m.side_m, where);
      out->push_back(group);
    }
  };
  read_groups(boards, "boards", &config.boards);
  read_groups(constellations, "constellations", &config.constellations);
  return config;
}

MarkerConfig ReadMarkerConfig(const std::string& path) {
  const std::string base = fs::path(path).parent_path().string();
  return ParseMarkerConfig(ParseJsonFile(path), base.empty() ? "." : base, "'" + path + "'");
}

}  // namespace monotag
