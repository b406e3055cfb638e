#pragma once
// The scale evidence of static markers in a visual map: each keyframe's view of a marker
// (the camera centre in the map and, measured in metres, in the marker's frame) and the
// similarity between the two fitted to such views. Metricisation and interval closure
// share them.

#include <map>
#include <optional>
#include <set>
#include <vector>

#include "monotag/core/map.h"

namespace monotag {

struct AnchorView {
  Eigen::Vector3d centre_map, centre_marker;
  Eigen::Quaterniond map_from_camera, marker_from_camera;
  KeyFrameId keyframe;
  const KeyFrameMarker* observation = nullptr;  // into the map the views were taken from
};

// Resolved full-weight observations of each marker, one per keyframe; counts the
// observations and the keyframes with any of them when asked.
std::map<int, std::vector<AnchorView>> AnchorViews(const Map& map, int* observations,
                                                   int* keyframes);

// The similarity marker_from_map: rotation from the camera orientations (a short, nearly
// straight path leaves the centres alone blind to rotations about it), then scale and
// translation from the centres. None when the centres do not span a direction.
std::optional<Sim3d> FitSimilarity(const std::vector<AnchorView>& views);

// The largest marker-measured camera travel between two of `views` (metres).
double MarkerTravel(const std::vector<AnchorView>& views);

// Whether `keyframe` holds a full-weight observation of an anchor registered in `map`.
bool SeesRegisteredAnchor(const Map& map, const KeyFrame& keyframe);

// Candidate anchors of a metric map that await their interval closure: never seen in a
// keyframe together with a registered anchor, and not yet closure-checked.
std::set<int> AnchorsAwaitingClosure(const Map& map);

}  // namespace monotag
