// The Atlas file: a round trip keeps every byte, and damaged files (truncated, flipped,
// another version, contents that contradict themselves) are refused with an IoError that
// names the file, never a crash.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "monotag/core/atlas_file.h"
#include "monotag/core/errors.h"
#include "monotag/core/hash.h"

namespace monotag {
namespace {

Camera TestCamera() { return Camera(CameraModelType::kPinhole, 640, 480, {500.0, 500.0, 319.5, 239.5}); }

AtlasProvenance Provenance() {
  return {TestCamera(), "DICT_4X4_50", 8, 1.2, "recording", "test"};
}

// Two maps: a metric one with three keyframes, shared points, a tree, a loop edge and a
// registered anchor; an arbitrary-scale one with one keyframe and no points.
Atlas MakeAtlas() {
  Atlas atlas;
  Map& map = atlas.CreateMap();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pixel(0.0, 400.0);
  std::vector<KeyFrameId> kfs;
  for (int k = 0; k < 3; ++k) {
    KeyFrame kf;
    kf.frame = FrameId(5 * k);
    kf.timestamp_ns = 1000000 * k;
    kf.camera_from_world = Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * k, Eigen::Vector3d::UnitY())),
                                   Eigen::Vector3d(-0.05 * k, 0.0, 0.0));
    for (int i = 0; i < 30; ++i) {
      KeyPointObservation o;
      o.pixel = Eigen::Vector2d(pixel(rng), pixel(rng));
      o.bearing = Eigen::Vector3d(o.pixel.x() - 320, o.pixel.y() - 240, 500).normalized();
      o.octave = i % 8;
      o.angle_rad = 0.01f * i;
      for (size_t b = 0; b < o.descriptor.size(); ++b) o.descriptor[b] = static_cast<uint8_t>(rng());
      kf.keypoints.push_back(o);
    }
    KeyFrameMarker m;
    m.id = 3;
    m.side_m = 0.048;
    m.corners_px = {Eigen::Vector2d(10, 10), Eigen::Vector2d(40, 10), Eigen::Vector2d(40, 40), Eigen::Vector2d(10, 40)};
    m.resolved = true;
    m.camera_from_marker = {Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 0.5))};
    kf.markers.push_back(m);
    kfs.push_back(map.AddKeyFrame(kf));
  }
  for (int p = 0; p < 20; ++p) {
    const MapPointId id = map.AddMapPoint(Eigen::Vector3d(0.01 * p, 0.02, 1.0), map.keyframe(kfs[0]).keypoints[p].descriptor, kfs[0]);
    for (int k = 0; k < 3; ++k)
      if (p < 15 || k > 0) map.AddObservation(kfs[k], p, id);
  }
  for (const KeyFrameId k : kfs) map.UpdateConnections(k);
  map.mutable_keyframe(kfs[0]).loop_edges.insert(kfs[2]);
  map.mutable_keyframe(kfs[2]).loop_edges.insert(kfs[0]);
  MarkerLandmark& anchor = map.mutable_marker(3);
  anchor.id = 3;
  anchor.side_m = 0.048;
  anchor.registered = true;
  anchor.world_from_marker = Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 0.5));
  map.SetMetric();
  map.BumpRevision();
  Map& second = atlas.CreateMap();
  KeyFrame lone;
  lone.keypoints.resize(1);
  lone.keypoints[0].bearing = Eigen::Vector3d::UnitZ();
  second.AddKeyFrame(lone);
  return atlas;
}

// Puts a valid checksum over a mutated payload, so the decoder's own checks are reached.
std::string Reseal(std::string bytes) {
  if (bytes.size() < 32) return bytes;
  Fnv1aHash hash;
  hash.Add(bytes.data() + 32, bytes.size() - 32);
  const uint64_t checksum = hash.value();
  const uint64_t payload = bytes.size() - 32;
  std::memcpy(&bytes[16], &payload, 8);
  std::memcpy(&bytes[24], &checksum, 8);
  return bytes;
}

std::string RefusalOf(const std::string& bytes) {
  try {
    DecodeAtlas(bytes, "test.atlas");
  } catch (const IoError& e) {
    return e.what();
  }
  return "";
}

TEST(AtlasFile, ARoundTripKeepsEveryByte) {
  const Atlas atlas = MakeAtlas();
  const std::string bytes = EncodeAtlas(atlas, Provenance());
  LoadedAtlas loaded = DecodeAtlas(bytes, "test.atlas");
  ASSERT_EQ(loaded.atlas.maps().size(), 2u);
  const Map& map = *loaded.atlas.maps()[0];
  EXPECT_TRUE(map.metric());
  EXPECT_EQ(map.revision(), 1);
  EXPECT_EQ(map.keyframes().size(), 3u);
  EXPECT_EQ(map.map_points().size(), 20u);
  EXPECT_TRUE(map.markers().at(3).registered);
  EXPECT_EQ(map.keyframes().rbegin()->second.frame, FrameId(10));
  EXPECT_EQ(loaded.provenance.marker_dictionary, "DICT_4X4_50");
  EXPECT_EQ(loaded.provenance.camera->fx(), 500.0);
  // Everything survives: the loaded Atlas encodes to the same bytes.
  Atlas again = std::move(loaded.atlas);
  EXPECT_EQ(EncodeAtlas(again, Provenance()), bytes);
  // New ids follow the loaded ones.
  EXPECT_EQ(again.maps()[0]->AddKeyFrame(KeyFrame()), KeyFrameId(3));
}

TEST(AtlasFile, EveryTruncationIsRefused) {
  const std::string bytes = EncodeAtlas(MakeAtlas(), Provenance());
  for (int percent = 0; percent < 100; ++percent) {
    const std::string why = RefusalOf(bytes.substr(0, bytes.size() * percent / 100));
    EXPECT_NE(why.find("test.atlas"), std::string::npos) << percent << "%: " << why;
  }
  EXPECT_NE(RefusalOf(bytes.substr(0, 100)).find("truncated"), std::string::npos);
  EXPECT_NE(RefusalOf(bytes.substr(0, 10)).find("not a MonoTag Atlas file"), std::string::npos);
}

TEST(AtlasFile, FlippedBytesAreRefusedOrDecodeSafely) {
  const std::string bytes = EncodeAtlas(MakeAtlas(), Provenance());
  std::mt19937 rng(11);
  int refused_by_checksum = 0, decoded_after_reseal = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string damaged = bytes;
    const int flips = 1 + trial % 4;
    for (int f = 0; f < flips; ++f) damaged[32 + rng() % (bytes.size() - 32)] ^= static_cast<char>(1 + rng() % 255);
    if (RefusalOf(damaged).find("checksum") != std::string::npos) ++refused_by_checksum;
    // With a valid checksum the decoder's own checks meet the damage: an error or an Atlas
    // that satisfies every invariant, never a crash.
    try {
      const LoadedAtlas loaded = DecodeAtlas(Reseal(damaged), "test.atlas");
      EXPECT_FALSE(EncodeAtlas(loaded.atlas, loaded.provenance).empty());
      ++decoded_after_reseal;
    } catch (const IoError&) {
    }
  }
  EXPECT_EQ(refused_by_checksum, 3000);
  EXPECT_LT(decoded_after_reseal, 3000);
}

TEST(AtlasFile, AnotherVersionOrContradictoryContentsAreNamed) {
  std::string bytes = EncodeAtlas(MakeAtlas(), Provenance());
  std::string versioned = bytes;
  versioned[8] = 9;
  EXPECT_NE(RefusalOf(versioned).find("format version 9"), std::string::npos) << RefusalOf(versioned);

  // A keyframe that observes a point which does not exist.
  Atlas broken = MakeAtlas();
  Map& map = *broken.maps()[0];
  map.EraseMapPoint(MapPointId(19));
  std::string encoded = EncodeAtlas(broken, Provenance());
  const LoadedAtlas fine = DecodeAtlas(encoded, "test.atlas");  // an erase keeps the map consistent
  EXPECT_EQ(fine.atlas.maps()[0]->map_points().size(), 19u);
  map.mutable_keyframe(KeyFrameId(1)).point_of_keypoint[19] = MapPointId(19);
  const std::string why = RefusalOf(EncodeAtlas(broken, Provenance()));
  EXPECT_NE(why.find("observes point 19, which does not exist"), std::string::npos) << why;
}

TEST(AtlasFile, AnotherCameraDictionaryOrPyramidIsRefused) {
  const LoadedAtlas loaded = DecodeAtlas(EncodeAtlas(MakeAtlas(), Provenance()), "test.atlas");
  const auto refusal = [&](const Camera& camera, const std::string& dictionary, int levels) -> std::string {
    try {
      CheckAtlasMatchesRun(loaded, "test.atlas", camera, dictionary, levels, 1.2);
    } catch (const IoError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(refusal(TestCamera(), "DICT_4X4_50", 8), "");
  EXPECT_EQ(refusal(TestCamera(), "", 8), "") << "a run without markers uses no anchor ids";
  const Camera other(CameraModelType::kPinhole, 640, 480, {505.0, 500.0, 319.5, 239.5});
  EXPECT_NE(refusal(other, "DICT_4X4_50", 8).find("another calibration"), std::string::npos);
  const Camera smaller(CameraModelType::kPinhole, 320, 240, {250.0, 250.0, 159.5, 119.5});
  EXPECT_NE(refusal(smaller, "DICT_4X4_50", 8).find("640x480 vs 320x240"), std::string::npos);
  EXPECT_NE(refusal(TestCamera(), "DICT_6X6_250", 8).find("DICT_4X4_50"), std::string::npos);
  EXPECT_NE(refusal(TestCamera(), "DICT_4X4_50", 6).find("8 levels"), std::string::npos);
}

}  // namespace
}  // namespace monotag
