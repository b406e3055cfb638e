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
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "monotag/core/camera.h"
#include "monotag/core/image.h"
#include "monotag/core/map.h"
#include "monotag/frontend/marker_admission.h"
#include "monotag/frontend/orb_extractor.h"
#include "monotag/tracker/map_events.h"
#include "monotag/tracker/place_recognition.h"
#include "monotag/tracker/publication.h"
#include "monotag/tracker/stage_timings.h"
#include "monotag/tracker/tracker_options.h"

namespace monotag {

class LoopConsistency;
struct FrameTrackingResult;
struct LoopResult;
struct MapMergeResult;

// What the marker front end saw in a frame: static-marker evidence for the map, and every
// detected quadrilateral (anchors, wrists, undeclared) to keep out of ORB extraction.
struct FrameMarkerInput {
  std::vector<KeyFrameMarker> anchors;
  std::vector<std::array<Eigen::Vector2d, 4>> mask_regions;
};

// The input of one frame from the marker front end: its static markers after admission
// (accepted ones as evidence at full weight, quality-rejected ones with a pose hypothesis
// as assist-only evidence) and every detected quadrilateral.
FrameMarkerInput MakeFrameMarkerInput(const std::vector<AdmittedMarker>& static_markers,
                                      std::vector<std::array<Eigen::Vector2d, 4>> quads, const MetricOptions& options);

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
  std::vector<AnchorSighting> anchors_in_view;  // accepted static markers of the frame
  // The frame's static-marker evidence while it has no metric pose: the final pass may
  // still pose it from the final map's registered anchors (then cleared).
  std::vector<KeyFrameMarker> markers_without_metric_pose;
  std::optional<FrameRecovery> recovered;  // set by the final pass
  // Up to kMaxPoseKeypoints of the ORB keypoints that carry the pose, spread over the
  // inliers (what `monotag replay` draws); empty for marker-only poses.
  std::vector<Eigen::Vector2f> pose_keypoints_px;
  static constexpr int kMaxPoseKeypoints = 200;
};

// What a tracked frame's pose rests on, kept for the final pass (slam/frame_refinement.h).
struct FramePointEvidence {  // 16 bytes: a long run keeps one per inlier of every frame
  Eigen::Vector2f pixel;
  int32_t point = -1;  // MapPointId value
  int16_t octave = 0;
};

struct FrameEvidence {
  MapId map;
  std::vector<FramePointEvidence> points;
  std::vector<KeyFrameMarker> anchors;  // the registered anchors the pose used
  int anchors_visible = 0;              // registered anchors in view
};

// A frame's image evidence, extracted before the tracker sees it: a pure function of the
// image and the marker input, so it may run ahead on another thread (PrepareFrame).
struct PreparedFrame {
  int64_t frame = 0;
  TimestampNs timestamp_ns = 0;
  OrbFeatures features;
  std::vector<KeyFrameMarker> markers;  // static-marker evidence (metric runs)
  double extraction_s = 0.0;
};

class MonocularTracker {
 public:
  MonocularTracker(const Camera& camera, const MonocularTrackerOptions& options);
  // Starts with the maps of a saved Atlas (atlas_file.h, already checked against this
  // camera): from its first frame the run relocalises in them (registered anchors, place
  // recognition), maps into them, and starts a new map only where none of them is seen.
  // `description` names the Atlas in the atlas_loaded event.
  MonocularTracker(const Camera& camera, const MonocularTrackerOptions& options, Atlas loaded,
                   std::string description);
  ~MonocularTracker();
  // A frame is processed in two halves. PrepareFrame reads no tracker state and may run on
  // another thread while the tracker processes the previous frame; frames must reach
  // ProcessPrepared in order. The result is the same bytes either way. `markers`: null for
  // a run without markers (ORB only).
  PreparedFrame PrepareFrame(int64_t frame, TimestampNs timestamp_ns, const Image& gray,
                             const FrameMarkerInput* markers = nullptr) const;
  void ProcessPrepared(PreparedFrame prepared);

  // The final passes: a global bundle adjustment of every map (frames follow their
  // keyframes, so every published pose benefits), then frames without a metric pose posed
  // by the registered anchors of the final metric maps (metric.recover_from_anchors).
  void Finish();

  const Atlas& atlas() const { return atlas_; }
  int loaded_maps() const { return loaded_maps_; }  // maps that came from a saved Atlas
  const std::vector<TrackedFrame>& frames() const { return frames_; }
  const std::vector<MapEvent>& events() const { return events_; }
  const Camera& camera() const { return camera_; }
  const MonocularTrackerOptions& options() const { return options_; }
  const StageTimings& timings() const { return timings_; }
  // The frame's final camera_from_world through its reference keyframe, if tracked.
  std::optional<Rigid3d> CameraFromWorld(const TrackedFrame& frame) const;

 private:
  // Every event goes through here (map_events.h lists the types); map -1: no map.
  void RecoverFromAnchors();
  // Retrospective recovery (slam/map_recovery.cc): features of frames without a pose (or,
  // when metric poses are wanted, with one at an arbitrary scale) are held while they may
  // still be recovered; the final pass localises them in the final map.
  void HoldForRecovery(const PreparedFrame& current, const TrackedFrame& record);
  // Whether a frame in map `map_index` counts as localised for recovery.
  bool LocalisedForRecovery(int map_index, bool metric) const;
  void RecoverFromMap();
  // Tracked frames solved again against the map from their kept evidence
  // (slam/frame_refinement.cc): the oldest while more than tracker.refine_frames_held_points
  // are held, the rest after the final optimisation.
  void KeepFrameEvidence(size_t record_index, FrameEvidence evidence);
  void RefineTrackedFrame(size_t record_index, const FrameEvidence& evidence);
  void RefineTrackedFrames();
  void Emit(EventType type, const PreparedFrame& at, int map_index, std::string detail);
  void Emit(EventType type, int64_t frame, TimestampNs timestamp_ns, int map_index, std::string detail);
  void TryInitialize(const PreparedFrame& current, TrackedFrame* record);
  // Starts tracking in an existing map through its registered anchors, or seeds a new metric
  // map from a strong anchor observation. True when the frame got a pose.
  bool TryMarkerStart(const PreparedFrame& current, TrackedFrame* record);
  void StartTracking(int map_index, KeyFrameId keyframe, int tracked, const Rigid3d& pose);
  void Track(const PreparedFrame& current, TrackedFrame* record);
  // The transition-map rule (docs/method.md): true when the current arbitrary-scale map has
  // had strong anchor evidence for transition_map_after_s without becoming metric.
  bool TransitionDue(const Map& map, const PreparedFrame& current);
  // In a metric map: the registered anchors give the pose where ORB tracking failed (and
  // may bring the ORB structure back), and refine it jointly where ORB tracking worked.
  void TrackWithMarkers(const Map& map, const PreparedFrame& current, const std::vector<MapPointId>& local_points,
                        bool seeded, const Rigid3d& predicted, FrameTrackingResult* tracked, std::string* source,
                        TrackedFrame* record);
  void AddKeyFrame(Map* map, const PreparedFrame& current, const FrameTrackingResult& tracked, bool triangulate);
  // A marker-seeded map gets its first ORB structure from a two-view reconstruction between
  // its last keyframe and this frame (relative rotation and points from the images, which
  // marker poses alone give far less precisely), at the scale of the marker-measured
  // baseline. True when the keyframe was made.
  bool SeedStructure(Map* map, const PreparedFrame& current, const Rigid3d& camera_from_world);
  // Metricisation attempts (arbitrary maps) and anchor registration (metric maps) after a keyframe.
  void UpdateMetricState(Map* map, const PreparedFrame& current);
  // Place recognition and loop closure after a new keyframe (events loop_rejected,
  // loop_accepted); a closed loop is followed by a global bundle adjustment.
  void TryLoopClosure(Map* map, KeyFrameId keyframe, const PreparedFrame& current);
  // A registered anchor seen again from a keyframe that shares no points with the keyframes
  // that saw it before: the anchors' pose of the keyframe is the loop constraint (events
  // marker_loop_accepted, marker_loop_rejected). True when a loop was closed.
  bool TryMarkerLoopClosure(Map* map, KeyFrameId keyframe, const PreparedFrame& current);
  // Another map seen again from the new keyframe: the two merge (map_merging.h) and
  // tracking goes on in the survivor.
  void TryMapMerge(KeyFrameId keyframe, const PreparedFrame& current);
  // A map without metric scale, its keyframe placed by the metric map `other_index` through
  // its frame (tracker_options.h, merge_by_frame): true and the place match of that
  // placement, or false (a merge_rejected event says why when the placement was found).
  bool PlaceByFrame(KeyFrameId keyframe, const PreparedFrame& current, int other_index, LoopResult* place,
                    std::string* evidence);
  // A metric map and another metric map share a well-seen registered anchor: they merge
  // rigidly through it (docs/method.md merge rule).
  void TryAnchorMerge(KeyFrameId keyframe, const PreparedFrame& current);
  // After either merge: global BA, place index, frame records and tracking state follow the
  // survivor; the map_merge event.
  void AdoptMerge(int current_index, int other_index, const MapMergeResult& merge, const std::string& evidence,
                  const PreparedFrame& current);
  // Refines an ORB pose jointly with the registered anchors it explains (source
  // marker+orb); false when most full-weight anchors in view contradict it.
  bool RefineWithAnchors(const Map& map, const PreparedFrame& current, FrameTrackingResult* tracked, std::string* source,
                         TrackedFrame* record) const;
  KeyFrameId MakeKeyFrame(Map* map, const PreparedFrame& frame, const Rigid3d& camera_from_world);
  // The record's rms_px and confidence from the ORB matches and the anchors (record's
  // marker_ids) that carry `camera_from_world`.
  void SetSupport(const Map& map, const PreparedFrame& frame, const std::vector<std::pair<int, MapPointId>>& matches,
                  const Rigid3d& camera_from_world, TrackedFrame* record) const;
  // The points of the reference keyframe and its most covisible ones; kept until the map's
  // structure or the reference keyframe changes (keyframes come every few frames).
  const std::vector<MapPointId>& LocalPoints(Map& map);
  // Adds a frame's tracking statistics to its points (the culling's evidence).
  void CountVisibility(Map& map, const FrameTrackingResult& tracked) const;
  std::vector<MapPointId> LocalPointsAround(const Map& map, KeyFrameId centre) const;
  // After a loss: descriptor matching against recent keyframes, PnP RANSAC on bearings, then
  // tracking from that pose. Returns the tracking result (ok = relocalised).
  FrameTrackingResult Relocalize(const Map& map, const PreparedFrame& current, KeyFrameId* keyframe) const;
  // One keyframe: its points' descriptors matched to the frame, an EPnP RANSAC consensus of
  // `min_consensus` (default min_relocalization_inliers), then tracking from its pose.
  FrameTrackingResult RelocalizeAgainst(const Map& map, const PreparedFrame& current, KeyFrameId keyframe,
                                        std::optional<int> min_consensus = std::nullopt) const;
  // The `places_to_try` keyframes of `map` place recognition finds most like the frame
  // (leaving out those already `tried`).
  FrameTrackingResult RelocalizeByPlaces(const Map& map, const PreparedFrame& current,
                                         const std::vector<KeyFrameId>& tried, int places_to_try,
                                         KeyFrameId* keyframe) const;
  // Lost, or about to start a new map: relocalisation in the Atlas's other maps (metric
  // ones first). On success tracking goes on in that map; the map left behind stays as it
  // is (it may merge later). True when the frame got a pose.
  bool ResumeInAnotherMap(const PreparedFrame& current, TrackedFrame* record);

  Camera camera_;
  MonocularTrackerOptions options_;
  OrbExtractor extractor_;
  Atlas atlas_;
  std::map<int, KeyFrameIndex> place_index_;  // per map
  std::map<int, std::unique_ptr<LoopConsistency>> loop_consistency_;  // per map
  std::vector<TrackedFrame> frames_;
  std::map<size_t, OrbFeatures> held_features_;  // index in frames_ -> features, for recovery
  std::map<size_t, FrameEvidence> frame_evidence_;  // index in frames_ -> its pose's evidence
  size_t frame_evidence_points_ = 0;                 // held in frame_evidence_
  std::optional<size_t> last_localised_;  // index in frames_ of the last frame localised (LocalisedForRecovery)
  std::optional<size_t> last_posed_;      // ... of the last frame with a pose in any map
  std::optional<size_t> first_posed_;     // ... of the first frame posed as it came, in any map
  std::vector<MapEvent> events_;
  StageTimings timings_;
  int loaded_maps_ = 0;
  std::string loaded_description_;  // emitted as atlas_loaded at the first frame

  bool tracking_ = false;
  int current_map_ = -1;
  std::optional<PreparedFrame> init_reference_;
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
  TimestampNs last_keyframe_ns_ = 0;  // of the last keyframe this run made
  int lost_frames_ = 0;
  std::string last_metricisation_reason_;  // logged once per change
  std::optional<TimestampNs> anchor_evidence_since_;  // continuous strong anchors, arbitrary map
  bool restart_at_anchor_ = false;  // an interval closure contradicted the map's scale
  std::optional<TimestampNs> anchors_explained_at_;   // the last pose the anchors supported
  Rigid3d last_pose_, velocity_;
};

}  // namespace monotag
