#pragma once
// Corrections of a whole map by per-keyframe similarities (loop closure, re-anchoring):
// the essential graph's edges, and applying solved keyframe similarities to keyframes,
// points, markers and frame anchors. Called by the tracker only.

#include <map>
#include <set>
#include <utility>
#include <vector>

#include "monotag/backend/pose_graph.h"
#include "monotag/core/map.h"

namespace monotag {

// Node index of every keyframe, in map order.
std::map<KeyFrameId, int> KeyFrameNodes(const Map& map);

// Spanning tree, loop edges and covisibility >= `min_weight`, measured from `poses`
// (camera_from_world similarities); pairs already in `inserted` are skipped and added.
void AddEssentialEdges(const Map& map, const std::map<KeyFrameId, int>& nodes,
                       const std::map<KeyFrameId, Sim3d>& poses, int min_weight,
                       std::set<std::pair<KeyFrameId, KeyFrameId>>* inserted, std::vector<PoseGraphEdge>* edges);

// Keyframes become rigid at their new similarity (camera units shrink by its scale, and so
// do their frame anchors); points follow their reference keyframe and markers the first
// keyframe that saw them, from `before` to `after`.
void ApplyKeyFrameSimilarities(Map* map, const std::map<KeyFrameId, Sim3d>& before,
                               const std::map<KeyFrameId, Sim3d>& after);

}  // namespace monotag
