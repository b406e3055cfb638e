#pragma once
// The map model: keyframes, map points, the covisibility graph and the spanning tree, and
// the Atlas that holds several maps. Plain data with invariant-keeping mutators; the tracker
// is the only module that calls the mutators (docs/architecture.md). Ids are assigned by the map
// that owns the object, never by global counters. Every frame's pose is stored relative to
// a reference keyframe, so a correction of the keyframe reaches its frames exactly once.

#include <array>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "monotag/core/descriptor.h"
#include "monotag/core/flat_map.h"
#include "monotag/core/ids.h"
#include "monotag/core/rigid3.h"
#include "monotag/core/sim3.h"
#include "monotag/core/time.h"

namespace monotag {

struct KeyPointObservation {
  Eigen::Vector2d pixel;
  Eigen::Vector3d bearing;  // unit ray through the camera model
  int octave = 0;
  float angle_rad = 0.0f;
  OrbDescriptor descriptor{};
};

struct MapPoint {
  MapPointId id;
  Eigen::Vector3d position_world = Eigen::Vector3d::Zero();
  OrbDescriptor descriptor{};  // the most representative of its observations
  FlatMap<KeyFrameId, int> observations;  // keyframe -> keypoint index
  KeyFrameId reference;                    // the keyframe that created it
  int times_visible = 0;  // predicted in view
  int times_found = 0;    // actually matched
};

// A static marker seen by a keyframe: its corners are the evidence (marker factors); the
// single-view pose is kept when admission resolved it (seeding, registration, scale).
struct KeyFrameMarker {
  int id = -1;
  double side_m = 0.0;
  std::array<Eigen::Vector2d, 4> corners_px;
  double weight = 1.0;  // 0.05 for assist-only evidence
  bool accepted = true;  // false for assist-only evidence (a quality-rejected neighbour)
  bool resolved = false;  // the first hypothesis is the marker's pose
  std::vector<Rigid3d> camera_from_marker;  // positive-depth pose hypotheses, best first
  double rms_px = 0.0;
};

// A static marker of a map. Registered markers enter the factor graph; candidates wait for
// their registration checks (docs/method.md).
struct MarkerLandmark {
  int id = -1;
  double side_m = 0.0;
  Rigid3d world_from_marker;
  bool registered = false;
  // First seen apart from every registered anchor (after a marker-free stretch), the marker
  // waits for its interval closure (the map's scale measured around it) before registering.
  bool closure_checked = false;
  // Its declared side does not explain its views (marker_side_fit.h): never registered.
  // measured_side_m is the side the views agree on at the map's scale.
  bool side_contradicted = false;
  double measured_side_m = 0.0;
};

struct KeyFrame {
  KeyFrameId id;
  FrameId frame;
  TimestampNs timestamp_ns = 0;
  Rigid3d camera_from_world;
  std::vector<KeyPointObservation> keypoints;
  std::vector<MapPointId> point_of_keypoint;  // invalid id where no map point
  KeyFrameId parent;                          // spanning tree (invalid for the root)
  std::set<KeyFrameId> children;
  FlatMap<KeyFrameId, int> covisibility;      // shared map points with other keyframes
  std::set<KeyFrameId> loop_edges;
  std::vector<KeyFrameMarker> markers;
};

// The descriptors of a keyframe's keypoints, in keypoint order.
std::vector<OrbDescriptor> KeyPointDescriptors(const KeyFrame& keyframe);

struct FrameAnchor {
  KeyFrameId reference;
  Rigid3d camera_from_reference;  // camera_from_world = camera_from_reference * reference's
};

// Everything a map holds but its frame anchors: what an Atlas file keeps (atlas_file.h).
struct MapParts {
  MapId id;
  int revision = 0;
  bool metric = false;
  KeyFrameId scale_contradicted_from;
  std::map<KeyFrameId, KeyFrame> keyframes;
  std::map<MapPointId, MapPoint> points;
  std::map<int, MarkerLandmark> markers;
};

// Why `parts` cannot be a map (an id that does not exist, an observation that is not
// mutual, a tree with a cycle, ...), or nullopt when it can.
std::optional<std::string> MapPartsInconsistency(const MapParts& parts);

class Map {
 public:
  explicit Map(MapId id) : id_(id) {}
  // A map rebuilt from consistent parts (MapPartsInconsistency); new ids follow the largest.
  static std::unique_ptr<Map> FromParts(MapParts parts);

  MapId id() const { return id_; }
  int revision() const { return revision_; }
  void BumpRevision() { ++revision_; }
  // Changes with every edit of the structure (keyframes, observations, points, covisibility),
  // not with values: what caches of local structure compare against.
  uint64_t structure_version() const { return structure_version_; }

  KeyFrameId AddKeyFrame(KeyFrame keyframe);  // assigns the id, links it into the tree later
  MapPointId AddMapPoint(const Eigen::Vector3d& position_world, const OrbDescriptor& descriptor, KeyFrameId reference);
  // Links keypoint `index` of `keyframe` to `point` (both must exist; the keypoint must be
  // free). Covisibility is updated by UpdateConnections.
  void AddObservation(KeyFrameId keyframe, int index, MapPointId point);
  void RemoveObservation(KeyFrameId keyframe, MapPointId point);
  void EraseMapPoint(MapPointId point);
  // Fuses `from` into `to` (a loop's duplicate): every keyframe observing `from` observes
  // `to` instead, unless it already does; `from` is erased.
  void ReplaceMapPoint(MapPointId from, MapPointId to);
  // Erases a keyframe: its observations go, its children are re-parented to their most
  // covisible remaining keyframe (or its parent). The root cannot be erased.
  void EraseKeyFrame(KeyFrameId keyframe);

  // Recomputes the covisibility of `keyframe` with every keyframe sharing a point and, when
  // it has no parent yet and is not the first keyframe, attaches it to the tree under its
  // most covisible keyframe.
  void UpdateConnections(KeyFrameId keyframe);
  // Keyframes sharing at least `min_weight` points, most covisible first (ties by id).
  std::vector<KeyFrameId> CovisibleKeyFrames(KeyFrameId keyframe, int min_weight = 1) const;
  // Whether `root` is `keyframe` or one of its ancestors in the spanning tree; during an
  // erase, `erased` (gone from the map) stands for a step to `erased_parent`.
  bool IsInSubtree(KeyFrameId keyframe, KeyFrameId root, KeyFrameId erased = KeyFrameId(),
                   KeyFrameId erased_parent = KeyFrameId()) const;

  // Static markers (metric SLAM). A map is metric once marker sides fix its scale.
  bool metric() const { return metric_; }
  void SetMetric() { metric_ = true; }
  const std::map<int, MarkerLandmark>& markers() const { return markers_; }
  MarkerLandmark& mutable_marker(int id) { return markers_[id]; }
  // Moves the whole map (keyframes, points, markers, frame anchors) by new_from_old, with
  // its scale: how an arbitrary-scale map becomes metric in one step.
  void ApplySimilarity(const Sim3d& new_from_old);

  struct AbsorbedIds {
    std::map<KeyFrameId, KeyFrameId> keyframes;  // other's id -> id here
    std::map<MapPointId, MapPointId> points;
  };
  // Moves everything of `other` (already expressed in this map's world) into this map under
  // fresh ids, and leaves `other` empty: an Atlas merge. Markers known here keep this map's
  // estimate; the other's root keyframe hangs under `attach_to` in the spanning tree.
  AbsorbedIds Absorb(Map* other, KeyFrameId attach_to);
  bool empty() const { return keyframes_.empty(); }

  // Frames anchored on `reference` after its camera units changed by `factor` (a Sim(3)
  // correction): their relative translations scale with it.
  void ScaleFrameAnchors(KeyFrameId reference, double factor);

  void SetFrameAnchor(FrameId frame, const FrameAnchor& anchor) { frame_anchors_[frame] = anchor; }
  void RemoveFrameAnchor(FrameId frame) { frame_anchors_.erase(frame); }
  const FrameAnchor* FindFrameAnchor(FrameId frame) const {
    const auto it = frame_anchors_.find(frame);
    return it == frame_anchors_.end() ? nullptr : &it->second;
  }
  std::optional<Rigid3d> FrameCameraFromWorld(FrameId frame) const;
  // Keyframes from `keyframe` on hold a scale an interval closure contradicted beyond
  // correction: the frames anchored to them have no metric pose.
  void SetScaleContradictedFrom(KeyFrameId keyframe) { scale_contradicted_from_ = keyframe; }
  bool scale_contradicted() const { return scale_contradicted_from_.valid(); }
  KeyFrameId scale_contradicted_from() const { return scale_contradicted_from_; }
  bool FrameScaleContradicted(FrameId frame) const;

  const KeyFrame& keyframe(KeyFrameId id) const;
  KeyFrame& mutable_keyframe(KeyFrameId id);
  const MapPoint& map_point(MapPointId id) const;
  MapPoint& mutable_map_point(MapPointId id);
  bool HasKeyFrame(KeyFrameId id) const { return keyframes_.count(id) > 0; }
  bool HasMapPoint(MapPointId id) const { return points_.count(id) > 0; }
  // Null when absent: one lookup where HasMapPoint and map_point would take two.
  const MapPoint* FindMapPoint(MapPointId id) const;
  MapPoint* FindMutableMapPoint(MapPointId id);
  const std::map<KeyFrameId, KeyFrame>& keyframes() const { return keyframes_; }
  const std::map<MapPointId, MapPoint>& map_points() const { return points_; }

 private:
  MapId id_;
  int revision_ = 0;
  uint64_t structure_version_ = 0;
  KeyFrameId::ValueType next_keyframe_ = 0;
  MapPointId::ValueType next_point_ = 0;
  std::map<KeyFrameId, KeyFrame> keyframes_;
  std::map<MapPointId, MapPoint> points_;
  std::map<FrameId, FrameAnchor> frame_anchors_;
  std::map<int, MarkerLandmark> markers_;
  bool metric_ = false;
  KeyFrameId scale_contradicted_from_;  // invalid: none

  const KeyFrame& keyframe_at(KeyFrameId id) const;
};

// Several maps: a persistent loss starts a new one; verified matches merge two (map_merging.h).
// The name a map has in outputs and events: "map_<index in the Atlas>".
std::string MapName(int index);

class Atlas {
 public:
  Map& CreateMap();
  // Appends a map whose id is its index (a loaded Atlas); throws otherwise.
  void Adopt(std::unique_ptr<Map> map);
  Map* current() { return maps_.empty() ? nullptr : maps_.back().get(); }
  const std::vector<std::unique_ptr<Map>>& maps() const { return maps_; }

 private:
  std::vector<std::unique_ptr<Map>> maps_;
};

}  // namespace monotag
