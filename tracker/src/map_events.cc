#include "monotag/tracker/map_events.h"

namespace monotag {

const char* EventTypeName(EventType type) {
  switch (type) {
    case EventType::kInitialization: return "initialization";
    case EventType::kNewMap: return "new_map";
    case EventType::kTransitionMap: return "transition_map";
    case EventType::kKeyFrame: return "keyframe";
    case EventType::kStructureRejected: return "structure_rejected";
    case EventType::kLost: return "lost";
    case EventType::kRelocalization: return "relocalization";
    case EventType::kMetricisation: return "metricisation";
    case EventType::kMetricisationRejected: return "metricisation_rejected";
    case EventType::kAnchorRegistration: return "anchor_registration";
    case EventType::kAnchorSideContradicted: return "anchor_side_contradicted";
    case EventType::kIntervalClosure: return "interval_closure";
    case EventType::kReAnchoring: return "re_anchoring";
    case EventType::kReAnchoringRolledBack: return "re_anchoring_rolled_back";
    case EventType::kScaleContradicted: return "scale_contradicted";
    case EventType::kLoopDetected: return "loop_detected";
    case EventType::kLoopRejected: return "loop_rejected";
    case EventType::kLoopAccepted: return "loop_accepted";
    case EventType::kMarkerLoopAccepted: return "marker_loop_accepted";
    case EventType::kMarkerLoopRejected: return "marker_loop_rejected";
    case EventType::kMapMerge: return "map_merge";
    case EventType::kMergeRejected: return "merge_rejected";
    case EventType::kFinalOptimization: return "final_optimization";
    case EventType::kMarkerLayoutBa: return "marker_layout_ba";
    case EventType::kRecovery: return "recovery";
    case EventType::kAtlasLoaded: return "atlas_loaded";
  }
  return "unknown";
}

}  // namespace monotag
