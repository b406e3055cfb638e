#pragma once
// Fusion of duplicate map points after a keyframe's triangulation (ORB-SLAM's search in
// neighbours, one direction): the new keyframe's points are projected into its
// neighbourhood; a point that finds a keypoint there either adds that observation (a free
// keypoint) or is merged with the point already on it. On a revisit this is what makes the
// new points the old ones again, so a place walked twice keeps one set of points.
//
// Of two points to merge the better observed one stays, and only if its position explains
// every observation of the other (in front of each camera, within the chi-square radius):
// a match in a repetitive texture must not pull observations onto a wrong point.

#include <vector>

#include "monotag/core/camera.h"
#include "monotag/core/map.h"
#include "monotag/tracker/tracker_options.h"

namespace monotag {

struct PointFusionResult {
  int merged = 0;        // duplicates merged into one point
  int observations = 0;  // observations added on free keypoints
  int targets = 0;       // keyframes searched
};

PointFusionResult FuseNewPoints(const Camera& camera, Map* map, KeyFrameId keyframe,
                                const PointFusionOptions& options = {});

}  // namespace monotag
