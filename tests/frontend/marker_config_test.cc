#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/frontend/marker_config.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;

// One folder per process: ctest runs these tests side by side, and they write the same names.
fs::path Dir() {
  const fs::path dir = fs::temp_directory_path() / ("monotag_marker_config_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

std::string Write(const std::string& name, const std::string& content) {
  const std::string path = (Dir() / name).string();
  WriteFileAtomically(path, content);
  return path;
}

const char* kLayout = R"({"schema":"monotag.constellation/1","name":"left","markers":[
  {"id":10,"side_m":0.03,"body_from_marker":{"t_m":[0,0,0.02],"q_wxyz":[1,0,0,0]}},
  {"id":11,"side_m":0.03,"body_from_marker":{"t_m":[0.03,0,0],"q_wxyz":[0.7071068,0,0.7071068,0]}}]})";

std::string ConfigError(const std::string& json) {
  try {
    ReadMarkerConfig(Write("markers.json", json));
  } catch (const monotag::Error& error) {  // a missing layout file is an IoError
    return error.what();
  }
  return "no error";
}

TEST(MarkerConfig, ReadsAnchorsWithRangesAndConstellations) {
  Write("left.json", kLayout);
  const MarkerConfig config = ReadMarkerConfig(Write("markers.json", R"({"schema":"monotag.markers/1",
    "dictionary":"DICT_4X4_50","anchors":[{"ids":[0,"2-4"],"side_m":0.048},{"ids":[7],"side_m":0.1}],
    "constellations":[{"name":"left","ids":[10,11],"layout":"left.json"}]})"));
  EXPECT_EQ(config.anchor_side_m.size(), 5u);
  EXPECT_EQ(config.RoleOf(3), MarkerRole::kAnchor);
  EXPECT_EQ(config.RoleOf(1), MarkerRole::kUndeclared);
  EXPECT_EQ(config.RoleOf(11), MarkerRole::kConstellation);
  EXPECT_DOUBLE_EQ(*config.SideOf(7), 0.1);
  EXPECT_DOUBLE_EQ(*config.SideOf(10), 0.03);
  EXPECT_TRUE(config.IsStatic(0));
  EXPECT_FALSE(config.IsStatic(10));
  ASSERT_EQ(config.constellations.size(), 1u);
  EXPECT_NEAR(config.constellations[0].markers[1].group_from_marker.translation.x(), 0.03, 1e-12);
}

TEST(MarkerConfig, ErrorsNameTheEntry) {
  Write("left.json", kLayout);
  EXPECT_NE(ConfigError(R"({"dictionary":"DICT_4X4_50","anchors":[{"ids":[0,1],"side_m":0.05},{"ids":["1-2"],"side_m":0.05}]})")
                .find("anchors[1]: id 1 is already declared"),
            std::string::npos);
  EXPECT_NE(ConfigError(R"({"dictionary":"DICT_4X4_50","anchors":[{"ids":[10],"side_m":0.05}],
      "constellations":[{"name":"left","layout":"left.json"}]})").find("id 10 is already declared"),
            std::string::npos);
  EXPECT_NE(ConfigError(R"({"dictionary":"DICT_5X5_9","anchors":[]})").find("unknown marker dictionary"), std::string::npos);
  EXPECT_NE(ConfigError(R"({"anchors":[]})").find("needs a 'dictionary'"), std::string::npos);  // no silent default
  EXPECT_NE(ConfigError(R"({"dictionary":"DICT_4X4_50","anchors":[{"ids":[0],"side_m":0}]})").find("anchors[0]: side_m must be positive"), std::string::npos);
  EXPECT_NE(ConfigError(R"({"dictionary":"DICT_4X4_50","anchors":[{"ids":[50],"side_m":0.05}]})").find("not in DICT_4X4_50"), std::string::npos);
  EXPECT_NE(ConfigError(R"({"dictionary":"DICT_4X4_50","constellations":[{"name":"r","layout":"missing.json"}]})").find("does not exist"), std::string::npos);
  EXPECT_NE(ConfigError(R"({"dictionary":"DICT_4X4_50","anchors":[{"ids":[0],"side":0.05}]})").find("unknown key 'side'"), std::string::npos);
  EXPECT_NE(ConfigError(R"({"dictionary":"DICT_4X4_50","constellations":[{"name":"left","ids":[10],"layout":"left.json"}]})").find("differ"), std::string::npos);
}

}  // namespace
}  // namespace monotag

namespace monotag {
namespace {

// Ids and ranges beyond the dictionary are refused before a range is expanded: "0-2147483647"
// looped forever, [4294967296] became id 0, "0-4294967296" became 0-0, "0-100000000"
// allocated 400 MB first (issue 21, defect 5).
TEST(MarkerConfig, IdsBeyondTheDictionaryAreRefusedBeforeExpansion) {
  const auto with_ids = [](const std::string& ids) {
    return ConfigError(R"({"dictionary":"DICT_4X4_50","anchors":[{"ids":)" + ids + R"(,"side_m":0.048}]})");
  };
  for (const std::string ids : {R"(["0-2147483647"])", "[4294967296]", R"(["0-4294967296"])", R"(["0-100000000"])",
                                "[50]", "[-1]", "[18446744073709551615]"})
    EXPECT_NE(with_ids(ids).find("is not in DICT_4X4_50 (0..49)"), std::string::npos) << ids << ": " << with_ids(ids);
  for (const std::string ids : {R"(["3-1"])", R"(["4-"])", R"(["a-b"])", R"(["1-2x"])", R"(["99999999999999999999-1"])"})
    EXPECT_NE(with_ids(ids).find("bad id range"), std::string::npos) << ids << ": " << with_ids(ids);
  EXPECT_EQ(with_ids(R"([0, "4-7", "49-49"])"), "no error");
}

}  // namespace
}  // namespace monotag

namespace monotag {
namespace {

// A layout may give a marker's four corners in the body frame instead of its pose: the
// pose is their rigid fit, and corners that are no square of the declared side are refused.
TEST(MarkerConfig, ALayoutMarkerMayBeGivenByItsCorners) {
  // Marker 11 of kLayout: rotated 90 deg about y, at x = 0.03; its corners in the body frame.
  Write("corners.json", R"({"schema":"monotag.constellation/1","name":"left","markers":[
    {"id":10,"side_m":0.03,"body_from_marker":{"t_m":[0,0,0.02],"q_wxyz":[1,0,0,0]}},
    {"id":11,"side_m":0.03,"object_points_m":[[0.03,0.015,0.015],[0.03,0.015,-0.015],[0.03,-0.015,-0.015],[0.03,-0.015,0.015]]}]})");
  const MarkerConfig config = ReadMarkerConfig(Write("markers.json", R"({"dictionary":"DICT_4X4_50",
    "constellations":[{"name":"left","layout":"corners.json"}]})"));
  Write("left.json", kLayout);
  const MarkerConfig posed = ReadMarkerConfig(Write("markers_posed.json", R"({"dictionary":"DICT_4X4_50",
    "constellations":[{"name":"left","layout":"left.json"}]})"));
  const Rigid3d& from_corners = config.constellations[0].markers[1].group_from_marker;
  const Rigid3d& from_pose = posed.constellations[0].markers[1].group_from_marker;
  EXPECT_LT((from_corners.translation - from_pose.translation).norm(), 1e-9);
  EXPECT_LT(from_corners.rotation.angularDistance(from_pose.rotation), 1e-6);

  Write("bad_square.json", R"({"name":"left","markers":[
    {"id":10,"side_m":0.04,"object_points_m":[[0,0.015,0.015],[0,0.015,-0.015],[0,-0.015,-0.015],[0,-0.015,0.015]]}]})");
  EXPECT_NE(ConfigError(R"({"dictionary":"DICT_4X4_50","constellations":[{"name":"left","layout":"bad_square.json"}]})")
                .find("not a square of side 0.04"),
            std::string::npos);
  Write("both.json", R"({"name":"left","markers":[{"id":10,"side_m":0.03,"body_from_marker":{"t_m":[0,0,0],"q_wxyz":[1,0,0,0]},
    "object_points_m":[[0,0,0],[1,0,0],[1,1,0],[0,1,0]]}]})");
  EXPECT_NE(ConfigError(R"({"dictionary":"DICT_4X4_50","constellations":[{"name":"left","layout":"both.json"}]})")
                .find("not both"),
            std::string::npos);
  Write("three.json", R"({"name":"left","markers":[{"id":10,"side_m":0.03,"object_points_m":[[0,0,0],[1,0,0],[1,1,0]]}]})");
  EXPECT_NE(ConfigError(R"({"dictionary":"DICT_4X4_50","constellations":[{"name":"left","layout":"three.json"}]})")
                .find("expected 4 corners"),
            std::string::npos);
  Write("right.json", R"({"name":"right","markers":[{"id":20,"side_m":0.03,"body_from_marker":{"t_m":[0,0,0],"q_wxyz":[1,0,0,0]}}]})");
  EXPECT_NE(ConfigError(R"({"dictionary":"DICT_4X4_50","constellations":[{"name":"left","layout":"left.json"},
      {"name":"left","layout":"right.json"}]})").find("used twice"),
            std::string::npos);
}

}  // namespace
}  // namespace monotag
