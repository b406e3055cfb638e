#pragma once
// The marker configuration of a recording (markers.json, schema monotag.markers/1):
//   {"schema": "monotag.markers/1", "dictionary": "DICT_4X4_50",
//    "anchors": [{"ids": [0, 1, "4-7"], "side_m": 0.048}],          static anchors
//    "boards": [{"name": "sheet", "layout": "sheet.json"}],          rigid static groups
//    "constellations": [{"name": "left", "ids": [10, 11], "layout": "constellations/left.json"}]}
// Layout files (schema monotag.constellation/1 or monotag.board/1):
//   {"name": ..., "markers": [{"id": 10, "side_m": 0.03, "body_from_marker": {t_m, q_wxyz}}]}
// Id sets are disjoint: a wrist marker never becomes a static anchor.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "monotag/core/rigid3.h"

namespace monotag {

struct LayoutMarker {
  int id = 0;
  double side_m = 0.0;
  Rigid3d group_from_marker;
};

struct RigidMarkerGroup {
  std::string name;
  std::vector<LayoutMarker> markers;
};

enum class MarkerRole { kUndeclared, kAnchor, kBoard, kConstellation };

struct MarkerConfig {
  std::string dictionary = "DICT_4X4_50";
  std::map<int, double> anchor_side_m;  // static anchors without a known layout
  std::vector<RigidMarkerGroup> boards;
  std::vector<RigidMarkerGroup> constellations;

  MarkerRole RoleOf(int id) const;
  std::optional<double> SideOf(int id) const;
  // Static markers: anchors and board members (what the static map is built from).
  bool IsStatic(int id) const {
    const MarkerRole role = RoleOf(id);
    return role == MarkerRole::kAnchor || role == MarkerRole::kBoard;
  }
};

// Throws IoError for unreadable files, ConfigError naming the entry for overlapping id
// sets, unknown dictionaries, ids outside the dictionary, non-positive sizes, missing layouts.
MarkerConfig ReadMarkerConfig(const std::string& path);
MarkerConfig ParseMarkerConfig(const nlohmann::json& json, const std::string& base_dir,
                               const std::string& origin);

}  // namespace monotag
