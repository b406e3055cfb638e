// End to end: a map made after a loss merging into the map that places its keyframe's frame
// (`monotag run`, modes full and orb).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <unistd.h>

#include "e2e_support.h"
#include "monotag/core/file_io.h"
#include "monotag/core/trajectory.h"
#include "monotag/eval/evaluate.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;

using e2e::Monotag;
fs::path Temp(const std::string& name) { return e2e::TempPath("monotag_merge_", name); }

// room_loop's first 4 s (the desk and its anchors, then the walls to the east: the first
// map), a blank longer than tracking waits, then the turn back from walls the map never saw
// (frames 169 down to 41): a new map starts there without scale and, turning on, reaches the
// first map's walls. Keypoint-to-keypoint place checks are refused here
// (`loop_min_inliers` out of reach, as for a weak map with few points), so only the first
// map placing the new map's keyframe can join them. Rendered once per test process, in a
// folder of its own (ctest runs the tests below in parallel processes).
class MapMerge : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const fs::path walk = Temp("walk_" + std::to_string(getpid()));
    ASSERT_EQ(Monotag("synth --scenario room_loop --frames 170 --out " + walk.string() + " --force"), 0);
    std::vector<int> sources;
    for (int f = 0; f < 120; ++f) sources.push_back(f);
    sources.insert(sources.end(), 20, -1);
    for (int f = 169; f > 40; --f) sources.push_back(f);
    e2e::SplicedRecording(walk, Recording(), sources);
    fs::remove_all(walk);
  }
  static void TearDownTestSuite() { fs::remove_all(Recording()); }
  static fs::path Recording() { return Temp("rec_" + std::to_string(getpid())); }
  // The spliced recording in `mode`, into `merged` by default and into `apart` without the
  // frame merge; true when both runs exit 0.
  static bool RunWithAndWithoutTheMerge(const std::string& mode, const fs::path& merged, const fs::path& apart) {
    const std::string run = "run " + Recording().string() + " --mode " + mode +
                            " --force --set tracker.loop_min_inliers=100000 --out ";
    return Monotag(run + merged.string()) == 0 &&
           Monotag(run + apart.string() + " --set tracker.merge_by_frame=false") == 0;
  }
};

// Mode full: with the merge every frame after the blank is published metric, in one map, as
// near the truth as the frames before; without it none is.
TEST_F(MapMerge, AMapWithoutScaleMergesWhereTheMetricMapPlacesItsFrame) {
  const fs::path rec = Recording(), merged = Temp("merged"), apart = Temp("apart");
  ASSERT_TRUE(RunWithAndWithoutTheMerge("full", merged, apart));

  const std::string events = ReadTextFile((merged / "events.jsonl").string());
  EXPECT_NE(events.find("\"new_map\""), std::string::npos);
  const size_t merge = events.find("\"map_merge\"");
  ASSERT_NE(merge, std::string::npos);
  EXPECT_NE(events.rfind("placed by map_0", merge), std::string::npos);
  EXPECT_EQ(ReadTextFile((apart / "events.jsonl").string()).find("\"map_merge\""), std::string::npos);

  int after_blank = 0, after_blank_apart = 0;
  for (const nlohmann::json& record : e2e::ReadJsonLines(merged / "frames.jsonl")) {
    const nlohmann::json& camera = record["camera"];
    if (record["frame"].get<int>() < 140 || !camera["valid"].get<bool>()) continue;
    ++after_blank;
    EXPECT_EQ(camera["map_id"], "map_0");
    EXPECT_EQ(camera["metric_state"], "metric");
  }
  for (const nlohmann::json& record : e2e::ReadJsonLines(apart / "frames.jsonl"))
    after_blank_apart += record["frame"].get<int>() >= 140 && record["camera"]["valid"].get<bool>();
  EXPECT_GE(after_blank, 125);  // of 129
  EXPECT_EQ(after_blank_apart, 0);

  const Trajectory truth = ReadTumTrajectory((rec / "gt" / "camera.tum").string());
  const eval::EvalReport report = eval::Evaluate(eval::ReadEstimate(merged.string()), truth, {});
  ASSERT_EQ(report.maps.size(), 1u);
  const eval::MapReport& map = report.maps[0];
  const auto later = std::find_if(map.by_provenance.begin(), map.by_provenance.end(),
                                  [](const eval::ProvenanceReport& p) { return p.provenance == "metric-later"; });
  ASSERT_NE(later, map.by_provenance.end());
  std::printf("merged by frame: %d frames, SE(3) ATE %.2f mm; metric-later %d frames %.2f mm\n", map.frames,
              1000 * map.ate_rmse_m, later->frames, 1000 * later->ate_rmse_m);
  EXPECT_LT(map.ate_rmse_m, 0.005);
  EXPECT_LT(later->ate_rmse_m, 0.005);  // the merged map's frames as near as the rest
}

// Mode orb has no metric map: the newer map joins the older one the same way, and the
// frames after the blank are tracked in the first map's world at its scale.
TEST_F(MapMerge, WithoutMarkersANewerMapJoinsTheOlderOneThatPlacesItsFrame) {
  const fs::path rec = Recording(), merged = Temp("orb_merged"), apart = Temp("orb_apart");
  ASSERT_TRUE(RunWithAndWithoutTheMerge("orb", merged, apart));
  const std::string events = ReadTextFile((merged / "events.jsonl").string());
  const size_t merge = events.find("\"map_merge\"");
  ASSERT_NE(merge, std::string::npos);
  EXPECT_NE(events.rfind("placed by map_0", merge), std::string::npos);

  const auto after_blank_in_first_map = [](const fs::path& out) {
    int count = 0;
    for (const nlohmann::json& record : e2e::ReadJsonLines(out / "frames.jsonl"))
      count += record["frame"].get<int>() >= 140 && record["camera"]["valid"].get<bool>() &&
               record["camera"]["map_id"] == "map_0";
    return count;
  };
  EXPECT_GE(after_blank_in_first_map(merged), 125);  // of 129
  EXPECT_EQ(after_blank_in_first_map(apart), 0);

  const Trajectory truth = ReadTumTrajectory((rec / "gt" / "camera.tum").string());
  const eval::EvalReport report = eval::Evaluate(eval::ReadEstimate(merged.string()), truth, {});
  ASSERT_EQ(report.maps.size(), 1u);
  std::printf("orb, merged by frame: %d frames, Sim(3) ATE %.2f mm\n", report.maps[0].frames,
              1000 * report.maps[0].ate_rmse_m);
  EXPECT_GE(report.maps[0].frames, 240);  // of 269
  EXPECT_LT(report.maps[0].ate_rmse_m, 0.005);
}

}  // namespace
}  // namespace monotag
