#pragma once
// What a run publishes (docs/outputs.md): the camera block of every input frame's record,
// the maps with their static markers, and the events. The publication policy lives here,
// beside the trackers, for both of them: which poses are published (only metric maps unless
// arbitrary-scale output is asked for; never a stretch whose scale was contradicted), and
// how well each published pose explains the anchors in view (anchor consistency).

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "monotag/core/camera.h"
#include "monotag/core/rigid3.h"
#include "monotag/core/time.h"
#include "monotag/tracker/map_events.h"

namespace monotag {

class MonocularTracker;
struct FrameMarkers;
struct MarkerReconstruction;

// How well a published pose explains every accepted static marker of its map in the frame,
// including those it did not use: `consistent`, `residual-warning` (> 2.5 px), `conflict`
// (> 100 px or behind the camera) or `unobserved`.
struct AnchorConsistency {
  std::string status = "unobserved";
  std::vector<int> marker_ids;
  double max_rms_px = 0.0;
};

// A pose given to a frame by an offline pass over the final map, not by forward tracking.
struct FrameRecovery {
  // anchor-pose: the final map's registered anchors alone; prefix-pnp / short-gap-pnp: ORB
  // matching to the final map, before the first localisation / in a short gap of one map.
  std::string method;
  int inliers = 0;
  double rms_px = 0.0;
  double available_after_s = 0.0;  // from the frame's capture to the evidence that posed it
};

// The camera block of one frame's record.
struct CameraRecord {
  int64_t frame = 0;
  bool valid = false;
  Rigid3d world_from_camera;
  std::string source = "invalid";     // marker, marker+orb, orb, invalid
  std::string metric_state = "lost";  // metric, arbitrary-scale, lost
  std::string map_id;                 // empty when the frame belongs to no map
  int map_revision = 0;
  bool metric_recovered_later = false;  // tracked while arbitrary-scale, metric in the final map
  std::optional<FrameRecovery> recovered;
  int inliers = 0;                      // correspondences supporting the pose (4 per marker)
  double rms_px = 0.0;
  double confidence = 0.0;
  AnchorConsistency anchor_consistency;
  std::string reason = "no_markers";  // why the frame is invalid ("ok" when valid)
};

struct PublishedMarker {
  int id = -1;
  double side_m = 0.0;
  bool registered = false;  // a candidate's pose is not known yet
  bool side_contradicted = false;  // its views contradict its declared side: never registered
  double measured_side_m = 0.0;    // the side its views agree on, when contradicted
  Rigid3d world_from_marker;
  int observations = 0;  // observations its estimate rests on (keyframes or frames, below)
};

struct PublishedMap {
  std::string map_id;
  bool metric = false;
  bool published = false;  // its poses are in the output (maps/<map_id>.tum)
  int keyframes = -1;      // -1: not a keyframe map (marker-only mode)
  int map_points = -1;
  int root_marker = -1;                      // marker-only mode: the marker that is the world
  std::string observations_of = "keyframes";  // what PublishedMarker::observations counts
  std::vector<PublishedMarker> markers;
};

struct Publication {
  std::vector<CameraRecord> cameras;  // one per processed frame, in frame order
  std::vector<PublishedMap> maps;     // live maps only (merged-away maps vanish)
  std::vector<MapEvent> events;
};

// An accepted static-marker observation of a frame: what the consistency check measures.
struct AnchorSighting {
  int id = -1;
  std::array<Eigen::Vector2d, 4> corners_px;
};

// Registered anchors of one map: world_from_marker and side, by id.
using AnchorPoses = std::map<int, std::pair<Rigid3d, double>>;

AnchorConsistency CheckAnchorConsistency(const Camera& camera, const Rigid3d& world_from_camera,
                                         const std::vector<AnchorSighting>& sightings, const AnchorPoses& anchors);

// The SLAM modes, after MonocularTracker::Finish(): frames of maps that never became metric
// are published only when `publish_arbitrary_scale` (mode orb always publishes them).
Publication PublishTrackedRun(const MonocularTracker& tracker, bool publish_arbitrary_scale);

// Marker-only mode: `frames` are the reconstruction's input, in the same order.
Publication PublishMarkerRun(const Camera& camera, const std::vector<FrameMarkers>& frames,
                             const MarkerReconstruction& reconstruction, double max_frame_rms_px);

}  // namespace monotag
