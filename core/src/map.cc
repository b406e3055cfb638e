#include "monotag/core/map.h"

#include <algorithm>

#include "monotag/core/errors.h"

namespace monotag {

KeyFrameId Map::AddKeyFrame(KeyFrame keyframe) {
  ++structure_version_;
  keyframe.id = KeyFrameId(next_keyframe_++);
  keyframe.point_of_keypoint.assign(keyframe.keypoints.size(), MapPointId());
  keyframe.parent = KeyFrameId();
  keyframe.children.clear();
  keyframe.covisibility.clear();
  const KeyFrameId id = keyframe.id;
  keyframes_.emplace(id, std::move(keyframe));
  return id;
}

MapPointId Map::AddMapPoint(const Eigen::Vector3d& position_world, const OrbDescriptor& descriptor, KeyFrameId reference) {
  ++structure_version_;
  MapPoint point;
  point.id = MapPointId(next_point_++);
  point.position_world = position_world;
  point.descriptor = descriptor;
  point.reference = reference;
  const MapPointId id = point.id;
  points_.emplace(id, std::move(point));
  return id;
}

void Map::AddObservation(KeyFrameId keyframe, int index, MapPointId point) {
  ++structure_version_;
  KeyFrame& kf = mutable_keyframe(keyframe);
  MapPoint& mp = mutable_map_point(point);
  MONOTAG_CHECK(index >= 0 && index < static_cast<int>(kf.keypoints.size()), "keypoint index out of range");
  MONOTAG_CHECK(!kf.point_of_keypoint[index].valid(), "keypoint already observes a map point");
  MONOTAG_CHECK(!mp.observations.count(keyframe), "map point already observed by this keyframe");
  kf.point_of_keypoint[index] = point;
  mp.observations[keyframe] = index;
}

void Map::RemoveObservation(KeyFrameId keyframe, MapPointId point) {
  ++structure_version_;
  KeyFrame& kf = mutable_keyframe(keyframe);
  MapPoint& mp = mutable_map_point(point);
  const auto it = mp.observations.find(keyframe);
  if (it == mp.observations.end()) return;
  kf.point_of_keypoint[it->second] = MapPointId();
  mp.observations.erase(it);
}

void Map::EraseMapPoint(MapPointId point) {
  ++structure_version_;
  const MapPoint& mp = map_point(point);
  for (const auto& [keyframe, index] : mp.observations) mutable_keyframe(keyframe).point_of_keypoint[index] = MapPointId();
  points_.erase(point);
}

void Map::ReplaceMapPoint(MapPointId from, MapPointId to) {
  if (from == to) return;
  ++structure_version_;
  const FlatMap<KeyFrameId, int> observations = map_point(from).observations;
  for (const auto& [keyframe, index] : observations) {
    RemoveObservation(keyframe, from);
    if (!map_point(to).observations.count(keyframe)) AddObservation(keyframe, index, to);
  }
  points_.erase(from);
}

void Map::ScaleFrameAnchors(KeyFrameId reference, double factor) {
  for (auto& [frame, anchor] : frame_anchors_)
    if (anchor.reference == reference) anchor.camera_from_reference.translation *= factor;
}

void Map::UpdateConnections(KeyFrameId keyframe) {
  ++structure_version_;
  KeyFrame& kf = mutable_keyframe(keyframe);
  // Shared points counted in an array by keyframe id: a keyframe's ~1000 points times their
  // observers would otherwise be as many searches.
  std::vector<int> shared(static_cast<size_t>(next_keyframe_), 0);
  std::vector<KeyFrameId> sharing;
  for (const MapPointId& point : kf.point_of_keypoint) {
    if (!point.valid()) continue;
    for (const auto& [other, index] : map_point(point).observations)
      if (other != keyframe && shared[static_cast<size_t>(other.value())]++ == 0) sharing.push_back(other);
  }
  std::sort(sharing.begin(), sharing.end());
  FlatMap<KeyFrameId, int> counts;
  for (const KeyFrameId other : sharing) counts[other] = shared[static_cast<size_t>(other.value())];
  // Symmetric weights: drop stale edges, then set the new ones on both sides.
  for (const auto& [other, weight] : kf.covisibility)
    if (HasKeyFrame(other)) mutable_keyframe(other).covisibility.erase(keyframe);
  kf.covisibility = counts;
  for (const auto& [other, weight] : counts) mutable_keyframe(other).covisibility[keyframe] = weight;
  if (!kf.parent.valid() && keyframe != keyframes_.begin()->first) {
    // A keyframe that had no connections when it was made may have children by now: it
    // joins the tree under its most covisible keyframe outside its own subtree.
    for (const KeyFrameId candidate : CovisibleKeyFrames(keyframe)) {
      if (IsInSubtree(candidate, keyframe)) continue;
      kf.parent = candidate;
      mutable_keyframe(candidate).children.insert(keyframe);
      break;
    }
  }
}

bool Map::IsInSubtree(KeyFrameId keyframe, KeyFrameId root, KeyFrameId erased, KeyFrameId erased_parent) const {
  // At most one step per keyframe: a longer walk could only be a cycle, and is refused.
  size_t steps = 0;
  for (KeyFrameId walk = keyframe; walk.valid(); walk = walk == erased ? erased_parent : keyframe_at(walk).parent)
    if (walk == root || ++steps > keyframes_.size() + 1) return true;
  return false;
}

std::vector<KeyFrameId> Map::CovisibleKeyFrames(KeyFrameId keyframe, int min_weight) const {
  std::vector<std::pair<int, KeyFrameId>> ranked;
  for (const auto& [other, weight] : keyframe_at(keyframe).covisibility)
    if (weight >= min_weight) ranked.push_back({weight, other});
  std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  });
  std::vector<KeyFrameId> out;
  for (const auto& [weight, id] : ranked) out.push_back(id);
  return out;
}

void Map::EraseKeyFrame(KeyFrameId keyframe) {
  ++structure_version_;
  MONOTAG_CHECK(keyframe != keyframes_.begin()->first, "the root keyframe cannot be erased");
  KeyFrame& kf = mutable_keyframe(keyframe);
  for (size_t i = 0; i < kf.point_of_keypoint.size(); ++i)
    if (kf.point_of_keypoint[i].valid()) mutable_map_point(kf.point_of_keypoint[i]).observations.erase(keyframe);
  for (const auto& [other, weight] : kf.covisibility) mutable_keyframe(other).covisibility.erase(keyframe);
  const KeyFrameId parent = kf.parent;
  const std::set<KeyFrameId> children = kf.children;
  if (parent.valid()) mutable_keyframe(parent).children.erase(keyframe);
  // Frames anchored on the erased keyframe move to its parent, keeping their world poses.
  for (auto& [frame, anchor] : frame_anchors_) {
    if (anchor.reference != keyframe || !parent.valid()) continue;
    anchor.camera_from_reference =
        anchor.camera_from_reference * kf.camera_from_world * keyframe_at(parent).camera_from_world.Inverse();
    anchor.reference = parent;
  }
  keyframes_.erase(keyframe);
  for (const KeyFrameId child : children) {
    KeyFrame& c = mutable_keyframe(child);
    KeyFrameId new_parent = parent;
    for (const KeyFrameId candidate : CovisibleKeyFrames(child)) {
      // A child may not adopt one of its own descendants. The walk up may pass the erased
      // keyframe (a sibling's subtree): it goes on to its parent.
      if (!IsInSubtree(candidate, child, keyframe, parent)) {
        new_parent = candidate;
        break;
      }
    }
    c.parent = new_parent;
    if (new_parent.valid()) mutable_keyframe(new_parent).children.insert(child);
  }
}

std::optional<Rigid3d> Map::FrameCameraFromWorld(FrameId frame) const {
  const auto it = frame_anchors_.find(frame);
  if (it == frame_anchors_.end() || !HasKeyFrame(it->second.reference)) return std::nullopt;
  return it->second.camera_from_reference * keyframe_at(it->second.reference).camera_from_world;
}

bool Map::FrameScaleContradicted(FrameId frame) const {
  if (!scale_contradicted_from_.valid()) return false;
  const auto it = frame_anchors_.find(frame);
  return it != frame_anchors_.end() && !(it->second.reference < scale_contradicted_from_);
}

const KeyFrame& Map::keyframe(KeyFrameId id) const { return keyframe_at(id); }

const KeyFrame& Map::keyframe_at(KeyFrameId id) const {
  const auto it = keyframes_.find(id);
  MONOTAG_CHECK(it != keyframes_.end(), "unknown keyframe");
  return it->second;
}

KeyFrame& Map::mutable_keyframe(KeyFrameId id) {
  const auto it = keyframes_.find(id);
  MONOTAG_CHECK(it != keyframes_.end(), "unknown keyframe");
  return it->second;
}

const MapPoint& Map::map_point(MapPointId id) const {
  const auto it = points_.find(id);
  MONOTAG_CHECK(it != points_.end(), "unknown map point");
  return it->second;
}

const MapPoint* Map::FindMapPoint(MapPointId id) const {
  const auto it = points_.find(id);
  return it == points_.end() ? nullptr : &it->second;
}

MapPoint* Map::FindMutableMapPoint(MapPointId id) {
  const auto it = points_.find(id);
  return it == points_.end() ? nullptr : &it->second;
}

MapPoint& Map::mutable_map_point(MapPointId id) {
  const auto it = points_.find(id);
  MONOTAG_CHECK(it != points_.end(), "unknown map point");
  return it->second;
}

void Map::ApplySimilarity(const Sim3d& new_from_old) {
  const Sim3d old_from_new = new_from_old.Inverse();
  for (auto& [id, kf] : keyframes_) {
    // camera_from_new = camera_from_old * old_from_new, re-expressed at the new scale.
    Rigid3d& pose = kf.camera_from_world;
    const Eigen::Quaterniond rotation = pose.rotation * old_from_new.rotation;
    pose = Rigid3d(rotation, new_from_old.scale() * pose.translation - rotation * new_from_old.translation);
  }
  for (auto& [id, point] : points_) point.position_world = new_from_old * point.position_world;
  for (auto& [id, marker] : markers_) marker.world_from_marker = new_from_old.TransformPose(marker.world_from_marker);
  for (auto& [frame, anchor] : frame_anchors_) anchor.camera_from_reference.translation *= new_from_old.scale();
  ++revision_;
}

Map::AbsorbedIds Map::Absorb(Map* other, KeyFrameId attach_to) {
  MONOTAG_CHECK(other != this, "a map cannot absorb itself");
  ++structure_version_;
  ++other->structure_version_;
  MONOTAG_CHECK(HasKeyFrame(attach_to), "unknown keyframe to attach to");
  AbsorbedIds ids;
  for (const auto& [id, kf] : other->keyframes_) ids.keyframes[id] = KeyFrameId(next_keyframe_++);
  for (const auto& [id, point] : other->points_) ids.points[id] = MapPointId(next_point_++);
  auto keyframe_id = [&](KeyFrameId id) { return id.valid() ? ids.keyframes.at(id) : id; };
  // A point's reference keyframe may have been culled since it made the point (its id still
  // dates the point's birth for culling): it becomes the next keyframe that survived, which
  // keeps the order of births. The same holds for a frame anchored on a culled keyframe
  // whose parent was unknown: it had no pose, and gets none.
  auto surviving_keyframe_id = [&](KeyFrameId id) {
    if (!id.valid() || ids.keyframes.empty()) return KeyFrameId();
    const auto next = ids.keyframes.lower_bound(id);
    return next == ids.keyframes.end() ? ids.keyframes.rbegin()->second : next->second;
  };
  const KeyFrameId other_root = other->keyframes_.empty() ? KeyFrameId() : other->keyframes_.begin()->first;
  for (auto& [old_id, kf] : other->keyframes_) {
    kf.id = keyframe_id(old_id);
    for (MapPointId& p : kf.point_of_keypoint)
      if (p.valid()) p = ids.points.at(p);
    kf.parent = old_id == other_root ? attach_to : keyframe_id(kf.parent);
    std::set<KeyFrameId> children;
    for (const KeyFrameId c : kf.children) children.insert(keyframe_id(c));
    kf.children = children;
    FlatMap<KeyFrameId, int> covisibility;
    for (const auto& [k, w] : kf.covisibility) covisibility[keyframe_id(k)] = w;
    kf.covisibility = covisibility;
    std::set<KeyFrameId> loops;
    for (const KeyFrameId k : kf.loop_edges) loops.insert(keyframe_id(k));
    kf.loop_edges = loops;
    const KeyFrameId new_id = kf.id;
    keyframes_.emplace(new_id, std::move(kf));
  }
  if (other_root.valid()) mutable_keyframe(attach_to).children.insert(ids.keyframes.at(other_root));
  for (auto& [old_id, point] : other->points_) {
    point.id = ids.points.at(old_id);
    point.reference = surviving_keyframe_id(point.reference);
    FlatMap<KeyFrameId, int> observations;
    for (const auto& [k, index] : point.observations) observations[keyframe_id(k)] = index;
    point.observations = observations;
    const MapPointId new_id = point.id;
    points_.emplace(new_id, std::move(point));
  }
  for (const auto& [frame, anchor] : other->frame_anchors_)
    if (ids.keyframes.count(anchor.reference))
      frame_anchors_[frame] = {ids.keyframes.at(anchor.reference), anchor.camera_from_reference};
  for (const auto& [id, marker] : other->markers_) {
    MarkerLandmark& here = markers_[id];
    if (!here.registered) here = marker;
  }
  metric_ = metric_ || other->metric_;
  revision_ = std::max(revision_, other->revision_) + 1;
  other->keyframes_.clear();
  other->points_.clear();
  other->frame_anchors_.clear();
  other->markers_.clear();
  ++other->revision_;
  return ids;
}

std::vector<OrbDescriptor> KeyPointDescriptors(const KeyFrame& keyframe) {
  std::vector<OrbDescriptor> descriptors;
  descriptors.reserve(keyframe.keypoints.size());
  for (const KeyPointObservation& k : keyframe.keypoints) descriptors.push_back(k.descriptor);
  return descriptors;
}

std::string MapName(int index) { return "map_" + std::to_string(index); }

Map& Atlas::CreateMap() {
  maps_.push_back(std::make_unique<Map>(MapId(static_cast<MapId::ValueType>(maps_.size()))));
  return *maps_.back();
}

void Atlas::Adopt(std::unique_ptr<Map> map) {
  MONOTAG_CHECK(map && map->id().value() == static_cast<MapId::ValueType>(maps_.size()),
                "an adopted map's id must be its index in the Atlas");
  maps_.push_back(std::move(map));
}

}  // namespace monotag
