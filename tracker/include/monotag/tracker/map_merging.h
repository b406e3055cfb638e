#pragma once
// Merging two maps of the Atlas through a verified place match (VerifyPlace between the
// current map's new keyframe and a keyframe of another map): the absorbed map is moved into
// the survivor's world by the match's similarity (rigid between metric maps, with its scale
// otherwise), its structure joins the survivor under fresh ids, the matched points are fused
// and a loop edge joins the two keyframes. The survivor is the metric map, or the older one
// when both have the same state: a metric scale is never replaced by an arbitrary one. The
// caller follows with a global BA, as after a loop.

#include "monotag/core/map.h"
#include "monotag/tracker/loop_closing.h"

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

}  // namespace monotag
