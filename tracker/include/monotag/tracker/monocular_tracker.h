#pragma once
// Monocular ORB SLAM, frame by frame and deterministic, optionally aided by static markers:
// two-view or marker-seeded initialisation, tracking against the local map with a
// constant-velocity prediction (jointly with the corners of registered anchors once the map
// is metric), keyframes on a schedule or when tracking thins out, triangulation and local
// bundle adjustment on every keyframe, metricisation and anchor registration, relocalisation
// against recent keyframes or registered anchors after a loss, and a new map when that keeps
// failing; loop closure and map merging at keyframes. The tracker is the only writer of the
// Atlas.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "monotag/core/camera.h"
#include "monotag/core/image.h"
#include "monotag/core/map.h"
#include "monotag/frontend/orb_extractor.h"
#include "monotag/tracker/frame_tracker.h"
#include "monotag/tracker/local_mapping.h"
#include "monotag/tracker/loop_closing.h"
#include "monotag/tracker/map_merging.h"
#include "monotag/tracker/marker_tracking.h"
#include "monotag/tracker/point_fusion.h"
#include "monotag/tracker/stage_timings.h"
#include "monotag/tracker/two_view_initializer.h"

namespace monotag {

struct MonocularTrackerOptions {
  OrbOptions orb;
  TwoViewOptions initialization;
  FrameTrackingOptions tracking;
  TriangulationOptions triangulation;
  LocalBundleOptions local_bundle;
  int min_initialization_matches = 100;
  int max_initialization_gap = 40;  // frames between the initialisation reference and now
  int keyframe_interval = 8;        // frames
  double keyframe_inlier_ratio = 0.7;  // of the reference keyframe's tracked points
  // Weak tracking (fewer inliers than this) takes a keyframe after `weak_keyframe_interval`
  // frames: in a fast turn towards unmapped space the map must grow before the old points
  // leave the view (ORB-SLAM's weak-tracking keyframe rule); not every frame, whose tiny
  // baselines would triangulate badly.
  int keyframe_min_inliers = 80;
  int weak_keyframe_interval = 3;
  int triangulation_neighbours = 6;
  int max_lost_frames = 15;         // then the next initialisation starts a new map
  bool cull_points = true;          // CullRecentMapPoints at every keyframe
  PointCullingOptions point_culling;
  // FuseNewPoints after every keyframe's triangulation. Off by default: it keeps a long
  // ORB-only recording's map small and its tracking steadier, but the metric (full) runs
  // measured less accurate with it (benchmarks/RESULTS.md, "Long recordings").
  bool fuse_points = false;
  PointFusionOptions point_fusion;
  bool cull_keyframes = true;       // CullRedundantKeyFrames after every local BA
  KeyFrameCullingOptions keyframe_culling;
  bool merge_maps = true;           // a map seen again from another one merges into it
  bool merge_by_place = true;       // false: only common anchors merge (metric maps)
  double merge_max_anchor_disagreement_m = 0.05;  // between anchors registered in both
  AnchorMergeOptions anchor_merge;
  int relocalization_keyframes = 10;   // most recent keyframes tried after a loss
  int relocalization_places = 5;       // then the best place-recognition candidates
  int min_relocalization_inliers = 30;
  int final_bundle_iterations = 30;  // 0: no final global bundle adjustment
  PlaceRecognitionOptions place_recognition;
  LoopOptions loop;
  MetricOptions metric;
};

// What the marker front end saw in a frame: static-marker evidence for the map, and every
// detected quadrilateral (anchors, wrists, undeclared) to keep out of ORB extraction.
struct FrameMarkerInput {
  std::vector<KeyFrameMarker> anchors;
  std::vector<std::array<Eigen::Vector2d, 4>> mask_regions;
};

struct TrackerEvent {
  std::string type;  // initialization, new_map, keyframe, lost, relocalization, metricisation,
                     // metricisation_rejected, anchor_registration, loop_rejected, loop_accepted
  int64_t frame = -1;
  TimestampNs timestamp_ns = 0;
  int map = -1;
  std::string detail;
};

struct TrackedFrame {
  int64_t frame = 0;
  TimestampNs timestamp_ns = 0;
  int map = -1;  // index in the Atlas, -1 when untracked
  int inliers = 0;
  std::string reason = "not_initialized";
  std::string source = "invalid";  // orb, marker, marker+orb
  bool metric_at_capture = false;  // the map was metric when the frame was tracked
  std::vector<int> marker_ids;     // registered anchors that supported the pose
  double marker_rms_px = 0.0;
  double rms_px = 0.0;      // support of the pose (pose_support.h): every observation carrying it
  double confidence = 0.0;
};

// A frame's image evidence, extracted before the tracker sees it: a pure function of the
// image and the marker input, so it may run ahead on another thread (PrepareFrame).
struct PreparedFrame {
  int64_t frame = 0;
  TimestampNs timestamp_ns = 0;
  OrbFeatures features;
  std::vector<KeyFrameMarker> anchors;  // static-marker evidence (metric runs)
  double extraction_s = 0.0;
};

class MonocularTracker {
 public:
  MonocularTracker(const Camera& camera, const MonocularTrackerOptions& options);
  // `markers`: null for a run without markers (ORB only).
  void ProcessFrame(int64_t frame, TimestampNs timestamp_ns, const Image& gray, const FrameMarkerInput* markers = nullptr);
  // The two halves of ProcessFrame. PrepareFrame reads no tracker state and may run on
  // another thread while the tracker processes the previous frame; frames must reach
  // ProcessPrepared in order. The result is the same bytes either way.
  PreparedFrame PrepareFrame(int64_t frame, TimestampNs timestamp_ns, const Image& gray,
                             const FrameMarkerInput* markers = nullptr) const;
  void ProcessPrepared(PreparedFrame prepared);

  // The final optimisation: a global bundle adjustment of every map. Frames follow their
  // keyframes, so every published pose benefits.
  void Finish();

  const Atlas& atlas() const { return atlas_; }
  const std::vector<TrackedFrame>& frames() const { return frames_; }
  const std::vector<TrackerEvent>& events() const { return events_; }
  const StageTimings& timings() const { return timings_; }
  // The frame's final camera_from_world through its reference keyframe, if tracked.
  std::optional<Rigid3d> CameraFromWorld(const TrackedFrame& frame) const;

 private:
  struct PendingFrame {
    int64_t frame;
    TimestampNs timestamp_ns;
    OrbFeatures features;
    std::vector<KeyFrameMarker> markers;  // static-marker evidence
  };
  void TryInitialize(const PendingFrame& current, TrackedFrame* record);
  // Starts tracking in an existing map through its registered anchors, or seeds a new metric
  // map from a strong anchor observation. True when the frame got a pose.
  bool TryMarkerStart(const PendingFrame& current, TrackedFrame* record);
  void StartTracking(int map_index, KeyFrameId keyframe, int tracked, const Rigid3d& pose);
  void Track(const PendingFrame& current, TrackedFrame* record);
  // The transition-map rule (docs/method.md): true when the current arbitrary-scale map has
  // had strong anchor evidence for transition_map_after_s without becoming metric.
  bool TransitionDue(const Map& map, const PendingFrame& current);
  // In a metric map: the registered anchors give the pose where ORB tracking failed (and
  // may bring the ORB structure back), and refine it jointly where ORB tracking worked.
  void TrackWithMarkers(const Map& map, const PendingFrame& current, const std::vector<MapPointId>& local_points,
                        bool seeded, const Rigid3d& predicted, FrameTrackingResult* tracked, std::string* source,
                        TrackedFrame* record);
  void AddKeyFrame(Map* map, const PendingFrame& current, const FrameTrackingResult& tracked, bool triangulate);
  // A marker-seeded map gets its first ORB structure from a two-view reconstruction between
  // its last keyframe and this frame (relative rotation and points from the images, which
  // marker poses alone give far less precisely), at the scale of the marker-measured
  // baseline. True when the keyframe was made.
  bool SeedStructure(Map* map, const PendingFrame& current, const Rigid3d& camera_from_world);
  // Metricisation attempts (arbitrary maps) and anchor registration (metric maps) after a keyframe.
  void UpdateMetricState(Map* map, const PendingFrame& current);
  // Place recognition and loop closure after a new keyframe (events loop_rejected,
  // loop_accepted); a closed loop is followed by a global bundle adjustment.
  void TryLoopClosure(Map* map, KeyFrameId keyframe, const PendingFrame& current);
  // A registered anchor seen again from a keyframe that shares no points with the keyframes
  // that saw it before: the anchors' pose of the keyframe is the loop constraint (events
  // marker_loop_accepted, marker_loop_rejected). True when a loop was closed.
  bool TryMarkerLoopClosure(Map* map, KeyFrameId keyframe, const PendingFrame& current);
  // Another map seen again from the new keyframe: the two merge (map_merging.h) and
  // tracking goes on in the survivor.
  void TryMapMerge(KeyFrameId keyframe, const PendingFrame& current);
  // A metric map and another metric map share a well-seen registered anchor: they merge
  // rigidly through it (docs/method.md merge rule).
  void TryAnchorMerge(KeyFrameId keyframe, const PendingFrame& current);
  // After either merge: global BA, place index, frame records and tracking state follow the
  // survivor; the map_merge event.
  void AdoptMerge(int current_index, int other_index, const MapMergeResult& merge, const std::string& evidence,
                  const PendingFrame& current);
  // Refines an ORB pose jointly with the registered anchors it explains (source
  // marker+orb); false when most full-weight anchors in view contradict it.
  bool RefineWithAnchors(const Map& map, const PendingFrame& current, FrameTrackingResult* tracked, std::string* source,
                         TrackedFrame* record) const;
  KeyFrameId MakeKeyFrame(Map* map, const PendingFrame& frame, const Rigid3d& camera_from_world);
  // The record's rms_px and confidence from the ORB matches and the anchors (record's
  // marker_ids) that carry `camera_from_world`.
  void SetSupport(const Map& map, const PendingFrame& frame, const std::vector<std::pair<int, MapPointId>>& matches,
                  const Rigid3d& camera_from_world, TrackedFrame* record) const;
  // The points of the reference keyframe and its most covisible ones; kept until the map's
  // structure or the reference keyframe changes (keyframes come every few frames).
  const std::vector<MapPointId>& LocalPoints(Map& map);
  // Adds a frame's tracking statistics to its points (the culling's evidence).
  void CountVisibility(Map& map, const FrameTrackingResult& tracked) const;
  std::vector<MapPointId> LocalPointsAround(const Map& map, KeyFrameId centre) const;
  // After a loss: descriptor matching against recent keyframes, PnP RANSAC on bearings, then
  // tracking from that pose. Returns the tracking result (ok = relocalised).
  FrameTrackingResult Relocalize(const Map& map, const PendingFrame& current, KeyFrameId* keyframe) const;
  FrameTrackingResult RelocalizeAgainst(const Map& map, const PendingFrame& current, KeyFrameId keyframe) const;

  Camera camera_;
  MonocularTrackerOptions options_;
  OrbExtractor extractor_;
  Atlas atlas_;
  std::map<int, KeyFrameIndex> place_index_;  // per map
  std::map<int, LoopConsistency> loop_consistency_;  // per map
  std::vector<TrackedFrame> frames_;
  std::vector<TrackerEvent> events_;
  StageTimings timings_;

  bool tracking_ = false;
  int current_map_ = -1;
  std::optional<PendingFrame> init_reference_;
  struct LocalPointsCache {
    MapId map;
    uint64_t structure_version = 0;
    KeyFrameId centre;
    std::vector<MapPointId> points;  // sorted
    std::vector<MapPoint*> resolved;  // the same points, valid while the structure is unchanged
  } local_points_;
  KeyFrameId reference_keyframe_;
  int reference_tracked_ = 0;
  int frames_since_keyframe_ = 0;
  int lost_frames_ = 0;
  std::string last_metricisation_reason_;  // logged once per change
  std::optional<TimestampNs> anchor_evidence_since_;  // continuous strong anchors, arbitrary map
  bool restart_at_anchor_ = false;  // an interval closure contradicted the map's scale
  std::optional<TimestampNs> anchors_explained_at_;   // the last pose the anchors supported
  Rigid3d last_pose_, velocity_;
};

}  // namespace monotag
