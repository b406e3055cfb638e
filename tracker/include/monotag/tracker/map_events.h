#pragma once
// Every event a run logs in events.jsonl (schema monotag.event/1, docs/outputs.md), in one
// place: the SLAM tracker and the marker-only reconstruction emit only these types.

#include <cstdint>
#include <string>

#include "monotag/core/time.h"

namespace monotag {

enum class EventType {
  // Map lifecycle
  kInitialization,     // a map's first pose: two-view (ORB) or marker-seeded
  kNewMap,             // a map started after the first one (after a loss, or marker-seeded)
  kTransitionMap,      // an arbitrary-scale map that saw anchors for long: a metric one starts
  kKeyFrame,           // a keyframe was added
  kStructureRejected,  // a marker-seeded map refused a two-view structure the markers contradict
  kLost,               // tracking lost
  kRelocalization,     // tracking resumed in an existing map
  // Metric scale
  kMetricisation,           // an arbitrary-scale map became metric (one similarity, whole map)
  kMetricisationRejected,   // the anchors did not agree on one similarity
  kAnchorRegistration,      // a static marker entered the factor graph
  kAnchorSideContradicted,  // a static marker's declared side disagrees with its views: never registered
  kIntervalClosure,         // the scale around a new anchor measured, no correction needed
  kReAnchoring,             // a Sim(3) interval correction committed
  kReAnchoringRolledBack,   // a Sim(3) interval correction failed a commit gate
  kScaleContradicted,       // a stretch's scale is beyond correction: not published
  // Loops and merges
  kLoopDetected,
  kLoopRejected,
  kLoopAccepted,
  kMarkerLoopAccepted,  // a registered anchor seen again closed a loop
  kMarkerLoopRejected,
  kMapMerge,
  kMergeRejected,
  // Offline passes
  kFinalOptimization,  // global bundle adjustment of a map
  kMarkerLayoutBa,     // marker-only mode: the bundle adjustment of the marker layout
  kRecovery,           // a span of frames without a pose given one by the final map's evidence
  kAtlasLoaded,        // the run started with the maps of a saved Atlas (--atlas-in)
};

// The snake_case name written in events.jsonl (`keyframe`, `map_merge`, ...).
const char* EventTypeName(EventType type);

struct MapEvent {
  EventType type = EventType::kKeyFrame;
  int64_t frame = -1;  // -1: not tied to one frame (written as null)
  TimestampNs timestamp_ns = 0;
  std::string map_id;  // empty: not tied to one map (written as null)
  std::string detail;
};

}  // namespace monotag
