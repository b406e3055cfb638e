#include <gtest/gtest.h>

#include "monotag/core/errors.h"
#include "monotag/core/map.h"

namespace monotag {
namespace {

KeyFrame MakeKeyFrame(int frame, double x, int keypoints) {
  KeyFrame kf;
  kf.frame = FrameId(frame);
  kf.camera_from_world = Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-x, 0, 0));
  kf.keypoints.resize(keypoints);
  return kf;
}

// Keyframes 0..3 along x; points 0..9 seen by 0,1,2; points 10..14 by 2,3.
struct Fixture {
  Map map{MapId(0)};
  std::vector<KeyFrameId> kfs;
  std::vector<MapPointId> points;
  Fixture() {
    for (int i = 0; i < 4; ++i) kfs.push_back(map.AddKeyFrame(MakeKeyFrame(10 * i, 0.1 * i, 20)));
    for (int p = 0; p < 15; ++p) points.push_back(map.AddMapPoint(Eigen::Vector3d(p, 0, 5), {}, kfs[0]));
    for (int p = 0; p < 10; ++p)
      for (int k = 0; k < 3; ++k) map.AddObservation(kfs[k], p, points[p]);
    for (int p = 10; p < 15; ++p)
      for (int k = 2; k < 4; ++k) map.AddObservation(kfs[k], p, points[p]);
    for (const KeyFrameId kf : kfs) map.UpdateConnections(kf);
  }
};

TEST(Map, CovisibilityIsSymmetricAndTheTreeFollowsIt) {
  Fixture f;
  EXPECT_EQ(f.map.keyframe(f.kfs[0]).covisibility.at(f.kfs[1]), 10);
  EXPECT_EQ(f.map.keyframe(f.kfs[1]).covisibility.at(f.kfs[0]), 10);
  EXPECT_EQ(f.map.keyframe(f.kfs[2]).covisibility.at(f.kfs[3]), 5);
  EXPECT_FALSE(f.map.keyframe(f.kfs[0]).covisibility.count(f.kfs[3]));
  EXPECT_EQ(f.map.CovisibleKeyFrames(f.kfs[2]), (std::vector<KeyFrameId>{f.kfs[0], f.kfs[1], f.kfs[3]}));
  EXPECT_EQ(f.map.CovisibleKeyFrames(f.kfs[2], 6).size(), 2u);
  EXPECT_FALSE(f.map.keyframe(f.kfs[0]).parent.valid());
  EXPECT_EQ(f.map.keyframe(f.kfs[1]).parent, f.kfs[0]);
  EXPECT_EQ(f.map.keyframe(f.kfs[3]).parent, f.kfs[2]);
  EXPECT_TRUE(f.map.keyframe(f.kfs[2]).children.count(f.kfs[3]));
  EXPECT_THROW(f.map.AddObservation(f.kfs[0], 0, f.points[0]), RunError);
}

// Caches of local structure (the tracker's local points) rely on this version.
TEST(Map, StructureVersionChangesWithStructureNotWithValues) {
  Fixture f;
  uint64_t version = f.map.structure_version();
  const auto changed = [&] {
    const bool result = f.map.structure_version() != version;
    version = f.map.structure_version();
    return result;
  };
  f.map.mutable_keyframe(f.kfs[1]).camera_from_world.translation.x() += 1.0;
  f.map.mutable_map_point(f.points[0]).position_world.z() += 1.0;
  f.map.BumpRevision();
  EXPECT_FALSE(changed());
  f.map.RemoveObservation(f.kfs[0], f.points[0]);
  EXPECT_TRUE(changed());
  f.map.AddObservation(f.kfs[0], 0, f.points[0]);
  EXPECT_TRUE(changed());
  f.map.UpdateConnections(f.kfs[0]);
  EXPECT_TRUE(changed());
  f.map.ReplaceMapPoint(f.points[1], f.points[2]);
  EXPECT_TRUE(changed());
  ASSERT_NE(f.map.FindMapPoint(f.points[3]), nullptr);
  EXPECT_EQ(f.map.FindMapPoint(f.points[3])->observations.size(), 3u);
  f.map.EraseMapPoint(f.points[3]);
  EXPECT_TRUE(changed());
  EXPECT_EQ(f.map.FindMapPoint(f.points[3]), nullptr);
  EXPECT_EQ(f.map.FindMutableMapPoint(f.points[3]), nullptr);
  f.map.AddKeyFrame(MakeKeyFrame(50, 0.5, 20));
  EXPECT_TRUE(changed());
  f.map.EraseKeyFrame(f.kfs[3]);
  EXPECT_TRUE(changed());
  Map other{MapId(1)};
  other.AddKeyFrame(MakeKeyFrame(60, 0.6, 20));
  const uint64_t other_version = other.structure_version();
  f.map.Absorb(&other, f.kfs[0]);
  EXPECT_TRUE(changed());
  EXPECT_NE(other.structure_version(), other_version);
}

TEST(Map, FramesFollowTheirReferenceKeyFrameExactlyOnce) {
  Fixture f;
  const Rigid3d camera_from_reference(Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY())),
                                      Eigen::Vector3d(0.01, 0, 0));
  f.map.SetFrameAnchor(FrameId(25), {f.kfs[2], camera_from_reference});
  const Rigid3d before = *f.map.FrameCameraFromWorld(FrameId(25));
  // A correction of the keyframe moves the frame with it.
  const Rigid3d correction(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0.05, 0));
  f.map.mutable_keyframe(f.kfs[2]).camera_from_world = f.map.keyframe(f.kfs[2]).camera_from_world * correction;
  const Rigid3d after = *f.map.FrameCameraFromWorld(FrameId(25));
  EXPECT_LT((after.translation - (before * correction).translation).norm(), 1e-12);
  EXPECT_FALSE(f.map.FrameCameraFromWorld(FrameId(99)).has_value());
}

// A contradicted scale covers the frames anchored to keyframes from the given one on.
TEST(Map, FramesOfAContradictedStretchAreFlagged) {
  Fixture f;
  for (int k = 0; k < 4; ++k) f.map.SetFrameAnchor(FrameId(10 * k + 1), {f.kfs[k], Rigid3d()});
  EXPECT_FALSE(f.map.scale_contradicted());
  EXPECT_FALSE(f.map.FrameScaleContradicted(FrameId(31)));
  f.map.SetScaleContradictedFrom(f.kfs[2]);
  EXPECT_TRUE(f.map.scale_contradicted());
  EXPECT_FALSE(f.map.FrameScaleContradicted(FrameId(1)));
  EXPECT_FALSE(f.map.FrameScaleContradicted(FrameId(11)));
  EXPECT_TRUE(f.map.FrameScaleContradicted(FrameId(21)));
  EXPECT_TRUE(f.map.FrameScaleContradicted(FrameId(31)));
  EXPECT_FALSE(f.map.FrameScaleContradicted(FrameId(99)));  // no anchor, no pose to flag
}

// A similarity moves every part of the map at once: camera-frame coordinates of points and
// markers scale by s (so pixels do not change) and frames follow their keyframes.
TEST(Map, SimilarityScalesEveryPartConsistently) {
  Fixture f;
  f.map.SetFrameAnchor(FrameId(25), {f.kfs[2], Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.02, 0, 0))});
  MarkerLandmark& marker = f.map.mutable_marker(7);
  marker.world_from_marker = Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.5, 0.1, 4.0));
  const Eigen::Vector3d point_before = f.map.keyframe(f.kfs[1]).camera_from_world * f.map.map_point(f.points[3]).position_world;
  const Eigen::Vector3d marker_before = (f.map.keyframe(f.kfs[3]).camera_from_world * marker.world_from_marker).translation;
  const Eigen::Vector3d centre_before = f.map.FrameCameraFromWorld(FrameId(25))->Inverse().translation;
  const Sim3d new_from_old(2.5, Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 0).normalized())),
                           Eigen::Vector3d(0.3, -0.2, 1.0));
  f.map.ApplySimilarity(new_from_old);
  const Eigen::Vector3d point_after = f.map.keyframe(f.kfs[1]).camera_from_world * f.map.map_point(f.points[3]).position_world;
  const Eigen::Vector3d marker_after =
      (f.map.keyframe(f.kfs[3]).camera_from_world * f.map.markers().at(7).world_from_marker).translation;
  EXPECT_LT((point_after - 2.5 * point_before).norm(), 1e-12);
  EXPECT_LT((marker_after - 2.5 * marker_before).norm(), 1e-12);
  const Eigen::Vector3d centre_after = f.map.FrameCameraFromWorld(FrameId(25))->Inverse().translation;
  EXPECT_LT((centre_after - new_from_old * centre_before).norm(), 1e-12);
}

TEST(Map, ErasingAKeyFrameKeepsFramePosesAndReparentsChildren) {
  Fixture f;
  f.map.SetFrameAnchor(FrameId(21), {f.kfs[2], Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.3, 0, 0))});
  const Rigid3d before = *f.map.FrameCameraFromWorld(FrameId(21));
  f.map.EraseKeyFrame(f.kfs[2]);
  EXPECT_FALSE(f.map.HasKeyFrame(f.kfs[2]));
  const Rigid3d after = *f.map.FrameCameraFromWorld(FrameId(21));
  EXPECT_LT((after.translation - before.translation).norm(), 1e-12);
  EXPECT_EQ(f.map.map_point(f.points[12]).observations.size(), 1u);
  EXPECT_FALSE(f.map.keyframe(f.kfs[0]).covisibility.count(f.kfs[2]));
  EXPECT_TRUE(f.map.keyframe(f.kfs[3]).parent.valid());
  EXPECT_NE(f.map.keyframe(f.kfs[3]).parent, f.kfs[2]);
  EXPECT_THROW(f.map.EraseKeyFrame(f.kfs[0]), RunError);
  f.map.EraseMapPoint(f.points[0]);
  EXPECT_FALSE(f.map.keyframe(f.kfs[0]).point_of_keypoint[0].valid());
}

// An Atlas merge: the absorbed map's keyframes, points, frames and markers arrive under
// fresh ids with every cross-reference rewritten; markers known here keep this map's value.
TEST(Map, AbsorbingAMapKeepsEveryReferenceAndPose) {
  Fixture here, there;
  here.map.mutable_marker(3).registered = true;
  here.map.mutable_marker(3).world_from_marker.translation = Eigen::Vector3d(1, 0, 0);
  there.map.mutable_marker(3).registered = true;
  there.map.mutable_marker(3).world_from_marker.translation = Eigen::Vector3d(9, 0, 0);
  there.map.mutable_marker(4).registered = true;
  there.map.SetFrameAnchor(FrameId(125), {there.kfs[2], Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.3, 0, 0))});
  const Rigid3d frame_before = *there.map.FrameCameraFromWorld(FrameId(125));
  const Eigen::Vector3d point_in_camera =
      there.map.keyframe(there.kfs[1]).camera_from_world * there.map.map_point(there.points[4]).position_world;

  const Map::AbsorbedIds ids = here.map.Absorb(&there.map, here.kfs[3]);
  EXPECT_TRUE(there.map.empty());
  EXPECT_EQ(here.map.keyframes().size(), 8u);
  EXPECT_EQ(here.map.map_points().size(), 30u);
  const KeyFrameId k1 = ids.keyframes.at(there.kfs[1]);
  const MapPointId p4 = ids.points.at(there.points[4]);
  EXPECT_EQ(here.map.keyframe(k1).point_of_keypoint[4], p4);
  EXPECT_EQ(here.map.map_point(p4).observations.count(k1), 1u);
  EXPECT_EQ(here.map.keyframe(k1).covisibility.at(ids.keyframes.at(there.kfs[0])), 10);
  EXPECT_LT((here.map.keyframe(k1).camera_from_world * here.map.map_point(p4).position_world - point_in_camera).norm(),
            1e-12);
  EXPECT_EQ(here.map.keyframe(ids.keyframes.at(there.kfs[0])).parent, here.kfs[3]);
  EXPECT_TRUE(here.map.keyframe(here.kfs[3]).children.count(ids.keyframes.at(there.kfs[0])));
  const Rigid3d frame_after = *here.map.FrameCameraFromWorld(FrameId(125));
  EXPECT_LT((frame_after.translation - frame_before.translation).norm(), 1e-12);
  EXPECT_EQ(here.map.markers().at(3).world_from_marker.translation.x(), 1.0);
  EXPECT_TRUE(here.map.markers().at(4).registered);
  EXPECT_THROW(here.map.Absorb(&here.map, here.kfs[0]), RunError);
}

// Keyframes along x, and points shared by pairs of them on the next free keypoints.
struct KeyFrameChain {
  Map* map;
  std::vector<KeyFrameId> keyframes;
  std::vector<int> next_keypoint;
  KeyFrameChain(Map* m, int count) : map(m), next_keypoint(count, 0) {
    for (int i = 0; i < count; ++i) keyframes.push_back(map->AddKeyFrame(MakeKeyFrame(i, 0.1 * i, 20)));
  }
  void Share(int a, int b, int count) {
    for (int n = 0; n < count; ++n) {
      const MapPointId point = map->AddMapPoint(Eigen::Vector3d(n, 0, 5), {}, keyframes[a]);
      map->AddObservation(keyframes[a], next_keypoint[a]++, point);
      map->AddObservation(keyframes[b], next_keypoint[b]++, point);
    }
  }
};

// Erasing a keyframe with two children: re-parenting one may look at a keyframe in the other
// child's subtree, whose way up passes the erased keyframe.
// Keyframe culling leaves a point's reference on the culled keyframe (the id still dates the
// point's birth). A later merge of that map must not fail on it (it threw map::at in mode orb
// after losses): the reference becomes the next keyframe that survived.
TEST(Map, AbsorbingAMapWhoseKeyFrameWasCulled) {
  Fixture here, there;
  const MapPointId born_at_culled = there.map.AddMapPoint(Eigen::Vector3d(0, 1, 5), {}, there.kfs[1]);
  there.map.AddObservation(there.kfs[2], 19, born_at_culled);
  there.map.AddObservation(there.kfs[3], 19, born_at_culled);
  there.map.SetFrameAnchor(FrameId(11), {there.kfs[1], Rigid3d()});
  there.map.EraseKeyFrame(there.kfs[1]);
  ASSERT_EQ(there.map.map_point(born_at_culled).reference, there.kfs[1]);
  Map::AbsorbedIds ids;
  ASSERT_NO_THROW(ids = here.map.Absorb(&there.map, here.kfs[3]));
  const MapPoint& point = here.map.map_point(ids.points.at(born_at_culled));
  EXPECT_EQ(point.reference, ids.keyframes.at(there.kfs[2]));
  EXPECT_TRUE(here.map.HasKeyFrame(point.reference));
  // The frame moved to the culled keyframe's parent before the merge and keeps its pose.
  EXPECT_TRUE(here.map.FrameCameraFromWorld(FrameId(11)).has_value());
}

TEST(Map, ErasingAKeyFrameWithSeveralSubtrees) {
  Map map{MapId(0)};
  KeyFrameChain chain(&map, 5);
  const std::vector<KeyFrameId>& k = chain.keyframes;
  auto share = [&](int a, int b, int count) { chain.Share(a, b, count); };
  share(0, 1, 5);
  share(1, 2, 5);
  share(1, 3, 5);
  share(3, 4, 3);
  share(2, 4, 8);  // keyframe 2 is closest to 4, which hangs under 3
  for (const KeyFrameId kf : k) map.UpdateConnections(kf);
  auto set_parent = [&](int child, int parent) {
    KeyFrame& c = map.mutable_keyframe(k[child]);
    if (c.parent.valid()) map.mutable_keyframe(c.parent).children.erase(k[child]);
    c.parent = k[parent];
    map.mutable_keyframe(k[parent]).children.insert(k[child]);
  };
  set_parent(1, 0);
  set_parent(2, 1);
  set_parent(3, 1);
  set_parent(4, 3);
  map.EraseKeyFrame(k[1]);
  for (const int i : {2, 3, 4}) EXPECT_TRUE(map.keyframe(k[i]).parent.valid()) << i;
  // Every keyframe still reaches the root.
  for (const int i : {2, 3, 4}) {
    KeyFrameId walk = k[i];
    int steps = 0;
    while (map.keyframe(walk).parent.valid() && steps < 10) walk = map.keyframe(walk).parent, ++steps;
    EXPECT_EQ(walk, k[0]) << i;
  }
}

// A keyframe made without connections (a marker-only keyframe) may have children by the
// time it shares points: it must not hang itself under one of them (a cycle in the tree
// made every later walk up endless).
TEST(Map, ALateConnectedKeyFrameJoinsTheTreeOutsideItsSubtree) {
  Map map{MapId(0)};
  KeyFrameChain chain(&map, 3);
  const std::vector<KeyFrameId>& k = chain.keyframes;
  auto share = [&](int a, int b, int count) { chain.Share(a, b, count); };
  map.UpdateConnections(k[1]);  // no points yet: no parent
  EXPECT_FALSE(map.keyframe(k[1]).parent.valid());
  share(1, 2, 10);
  map.UpdateConnections(k[2]);  // 2 hangs under 1
  ASSERT_EQ(map.keyframe(k[2]).parent, k[1]);
  share(0, 1, 3);  // 1 now sees the root, less than it sees its own child
  map.UpdateConnections(k[1]);
  EXPECT_EQ(map.keyframe(k[1]).parent, k[0]);
  EXPECT_TRUE(map.IsInSubtree(k[2], k[0]));
  EXPECT_FALSE(map.IsInSubtree(k[0], k[2]));
}

TEST(Atlas, MapsGetTheirOwnIds) {
  Atlas atlas;
  EXPECT_EQ(atlas.current(), nullptr);
  EXPECT_EQ(atlas.CreateMap().id(), MapId(0));
  EXPECT_EQ(atlas.CreateMap().id(), MapId(1));
  EXPECT_EQ(atlas.current()->id(), MapId(1));
  // Ids are per map: a new map's first keyframe is 0 again.
  EXPECT_EQ(atlas.current()->AddKeyFrame(KeyFrame()), KeyFrameId(0));
}

}  // namespace
}  // namespace monotag
