#pragma once
// Merging two maps of the Atlas, through a verified place match (below) or, between metric
// maps, through a well-seen common anchor (MergeMapsThroughAnchor). A place match is
// VerifyPlace between the current map's new keyframe and a keyframe of another map: the
// absorbed map is moved into
// the survivor's world by the match's similarity (rigid between metric maps, with its scale
// otherwise), its structure joins the survivor under fresh ids, the matched points are fused
// and a loop edge joins the two keyframes. The survivor is the metric map, or the older one
// when both have the same state: a metric scale is never replaced by an arbitrary one. The
// caller follows with a global BA, as after a loop.

#include "monotag/core/camera.h"
#include "monotag/core/map.h"
#include "monotag/tracker/tracker_options.h"
#include "slam/loop_closing.h"

namespace monotag {

struct MapMergeResult {
  bool current_survives = false;
  Map::AbsorbedIds ids;          // absorbed map's ids -> survivor's
  KeyFrameId current_keyframe;   // the current keyframe's id in the survivor
  double scale = 1.0;            // applied to the absorbed map
  int fused = 0;
};

// Whether the current map absorbs the other one (rather than the other way round).
bool CurrentMapSurvives(const Map& current, int current_index, const Map& other, int other_index);

// current_world_from_other_world implied by the verified place match.
Sim3d CurrentWorldFromOtherWorld(const Map& current, KeyFrameId keyframe, const Map& other, const LoopResult& place);

// The largest distance between an anchor registered in both maps and its counterpart moved
// by current_from_other; a negative value when the maps share no registered anchor. Two
// metric maps that disagree about a common anchor must not merge.
double CommonAnchorDisagreement(const Map& current, const Map& other, const Sim3d& current_from_other);

// `place` was verified with `keyframe` of `current` against `place.loop_keyframe` of `other`.
MapMergeResult MergeMaps(Map* current, KeyFrameId keyframe, Map* other, const LoopResult& place, bool current_survives);

// A static anchor registered in both metric maps and seen well enough in the current one
// (docs/method.md: ≥ 3 frames over ≥ 0.1 s with marker RMS ≤ 3 px): its id, or -1.
int CommonAnchorForMerge(const Camera& camera, const Map& current, const Map& other,
                         const AnchorMergeOptions& options);

// current_world_from_other_world through one anchor registered in both maps (rigid).
Sim3d CurrentWorldFromOtherWorldThroughAnchor(const Map& current, const Map& other, int marker);

// Merges two metric maps through a common anchor: rigidly, no points fused (the two parts
// are joined by the anchors' marker factors in the following global BA). The absorbed map's
// root hangs under the survivor's newest keyframe that sees the anchor.
MapMergeResult MergeMapsThroughAnchor(Map* current, KeyFrameId keyframe, Map* other, int marker,
                                      bool current_survives);

}  // namespace monotag
