// End to end: `monotag run --mode orb` (monocular visual odometry, arbitrary scale).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <map>
#include <nlohmann/json.hpp>

#include "e2e_support.h"
#include "monotag/core/file_io.h"
#include "monotag/core/trajectory.h"
#include "monotag/eval/evaluate.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;

using e2e::Monotag;
fs::path Temp(const std::string& name) { return e2e::TempPath("monotag_orb_", name); }

TEST(OrbRun, DeskLoopShapeIsAccurateAndRunsAreByteIdentical) {
  const fs::path rec = Temp("desk_rec"), out = Temp("desk_out"), again = Temp("desk_again");
  ASSERT_EQ(Monotag("synth --scenario no_markers --frames 90 --out " + rec.string() + " --force"), 0);
  ASSERT_EQ(Monotag("run " + rec.string() + " --mode orb --out " + out.string() + " --force"), 0);
  const Trajectory truth = ReadTumTrajectory((rec / "gt" / "camera.tum").string());
  const eval::EvalReport report = eval::Evaluate(eval::ReadEstimate(out.string()), truth, {});
  ASSERT_GE(report.maps.size(), 1u);
  const eval::MapReport& map = report.maps[0];
  double length = 0.0;
  for (size_t i = 1; i < truth.size(); ++i)
    length += (truth[i].world_from_body.translation - truth[i - 1].world_from_body.translation).norm();
  std::printf("no_markers orb: %d of 90 frames, Sim(3) ATE %.2f mm = %.3f %% of %.2f m\n", map.frames,
              map.ate_rmse_m * 1000, 100 * map.ate_rmse_m / length, length);
  EXPECT_EQ(map.align, "sim3");
  EXPECT_LE(map.ate_rmse_m, 0.005 * length);  // issue 4: <= 0.5 % of the trajectory length
  EXPECT_GE(map.frames, 0.95 * 90);
  ASSERT_EQ(Monotag("run " + rec.string() + " --mode orb --out " + again.string() + " --force"), 0);
  EXPECT_TRUE(ReadTextFile((out / "frames.jsonl").string()) == ReadTextFile((again / "frames.jsonl").string()));
  const std::string frames = ReadTextFile((out / "frames.jsonl").string());
  const nlohmann::json first = nlohmann::json::parse(frames.substr(0, frames.find('\n')));
  EXPECT_EQ(first["schema"], "monotag.frame/1");
  EXPECT_EQ(std::count(frames.begin(), frames.end(), '\n'), 90);  // one record per input frame
  // Every published pose states its support: inliers, their residual, a confidence.
  for (const nlohmann::json& record : e2e::ReadJsonLines(out / "frames.jsonl")) {
    const nlohmann::json& camera = record["camera"];
    if (!camera["valid"].get<bool>()) continue;
    EXPECT_GE(camera["inliers"].get<int>(), 30) << "frame " << record["frame"];
    EXPECT_GT(camera["rms_px"].get<double>(), 0.0) << "frame " << record["frame"];
    EXPECT_LT(camera["rms_px"].get<double>(), 2.5) << "frame " << record["frame"];
    EXPECT_GT(camera["confidence"].get<double>(), 0.2) << "frame " << record["frame"];
    EXPECT_LE(camera["confidence"].get<double>(), 1.0) << "frame " << record["frame"];
  }
}

// `tracker.refine_frames`: a tracked frame keeps its inliers and, after the final
// optimisation, is solved again against the final map (or earlier, against the map as it is
// then, when more than tracker.refine_frames_held_points are held). Keyframes are untouched,
// every frame keeps its validity, and the frames get nearer the truth.
TEST(OrbRun, TrackedFramesAreSolvedAgainstTheFinalMap) {
  const fs::path rec = Temp("refine_rec");
  ASSERT_EQ(Monotag("synth --scenario no_markers --frames 90 --out " + rec.string() + " --force"), 0);
  const Trajectory truth = ReadTumTrajectory((rec / "gt" / "camera.tum").string());
  struct Run {
    std::vector<nlohmann::json> records;
    double ate_m = 1.0, max_m = 1.0;
  };
  const auto run = [&](const std::string& name, const std::string& options) {
    const fs::path out = Temp(name);
    EXPECT_EQ(Monotag("run " + rec.string() + " --mode orb --out " + out.string() + " --force" + options), 0);
    Run result;
    result.records = e2e::ReadJsonLines(out / "frames.jsonl");
    const eval::EvalReport report = eval::Evaluate(eval::ReadEstimate(out.string()), truth, {});
    if (!report.maps.empty()) result.ate_m = report.maps[0].ate_rmse_m, result.max_m = report.maps[0].ate_max_m;
    return result;
  };
  const Run refined = run("refine_on", ""), early = run("refine_early", " --set tracker.refine_frames_held_points=20000"),
            kept = run("refine_off", " --set tracker.refine_frames=false");
  std::printf("no_markers orb, Sim(3) ATE: %.3f mm (max %.3f) refined, %.3f mm refined early, %.3f mm (max %.3f) as tracked\n",
              refined.ate_m * 1000, refined.max_m * 1000, early.ate_m * 1000, kept.ate_m * 1000, kept.max_m * 1000);
  std::set<int64_t> keyframes;
  for (const nlohmann::json& e : e2e::ReadJsonLines(Temp("refine_off") / "events.jsonl"))
    if (e["type"] == "keyframe") keyframes.insert(e["frame"].get<int64_t>());
  ASSERT_EQ(refined.records.size(), kept.records.size());
  int moved = 0;
  for (size_t i = 0; i < kept.records.size(); ++i) {
    const nlohmann::json &a = refined.records[i]["camera"], &b = kept.records[i]["camera"];
    ASSERT_EQ(a["valid"], b["valid"]) << "frame " << i;
    EXPECT_EQ(early.records[i]["camera"]["valid"], b["valid"]) << "frame " << i;
    if (!b["valid"].get<bool>()) continue;
    if (keyframes.count(static_cast<int64_t>(i)))
      EXPECT_EQ(a["world_from_camera"], b["world_from_camera"]) << "keyframe at frame " << i;
    else
      moved += a["world_from_camera"] != b["world_from_camera"];
  }
  EXPECT_GE(moved, 90 - static_cast<int>(keyframes.size()) - 5);
  EXPECT_LT(refined.ate_m, 0.75 * kept.ate_m);
  EXPECT_LT(refined.max_m, kept.max_m);
  EXPECT_LT(early.ate_m, 0.75 * kept.ate_m);
}

// `tracker.fuse_points` (off by default): the same evidence in fewer points, as accurate.
TEST(OrbRun, PointFusionKeepsFewerPointsAndTheAccuracy) {
  const fs::path rec = Temp("fusion_rec");
  ASSERT_EQ(Monotag("synth --scenario no_markers --frames 90 --out " + rec.string() + " --force"), 0);
  const Trajectory truth = ReadTumTrajectory((rec / "gt" / "camera.tum").string());
  double length = 0.0;
  for (size_t i = 1; i < truth.size(); ++i)
    length += (truth[i].world_from_body.translation - truth[i - 1].world_from_body.translation).norm();
  std::map<bool, int> points;
  for (const bool fuse : {false, true}) {
    const fs::path out = Temp(fuse ? "fusion_on" : "fusion_off");
    ASSERT_EQ(Monotag("run " + rec.string() + " --mode orb --out " + out.string() + " --force --set tracker.fuse_points=" +
                      (fuse ? "true" : "false")),
              0);
    const nlohmann::json summary = e2e::ReadJson(out / "summary.json");
    points[fuse] = summary["maps"][0]["map_points"].get<int>();
    const eval::EvalReport report = eval::Evaluate(eval::ReadEstimate(out.string()), truth, {});
    ASSERT_GE(report.maps.size(), 1u);
    std::printf("fusion %s: %d points, %d frames, Sim(3) ATE %.2f mm\n", fuse ? "on" : "off", points[fuse],
                report.maps[0].frames, 1000 * report.maps[0].ate_rmse_m);
    EXPECT_LE(report.maps[0].ate_rmse_m, 0.005 * length);
    EXPECT_GE(report.maps[0].frames, 0.95 * 90);
  }
  EXPECT_LT(points[true], points[false]);
}

// A blank stretch: invalid frames there (never an interpolated pose), then tracking resumes
// by relocalisation or in a new map.
TEST(OrbRun, BlankStretchIsInvalidThenTrackingResumes) {
  const fs::path rec = Temp("blank_rec"), out = Temp("blank_out");
  ASSERT_EQ(Monotag("synth --scenario no_markers --frames 80 --out " + rec.string() + " --force"), 0);
  e2e::BlackenFrames(rec, 40, 50);
  ASSERT_EQ(Monotag("run " + rec.string() + " --mode orb --out " + out.string() + " --force"), 0);
  const std::string frames = ReadTextFile((out / "frames.jsonl").string());
  std::vector<nlohmann::json> records;
  size_t start = 0;
  while (start < frames.size()) {
    const size_t end = frames.find('\n', start);
    records.push_back(nlohmann::json::parse(frames.substr(start, end - start)));
    start = end + 1;
  }
  ASSERT_EQ(records.size(), 80u);
  for (int f = 40; f < 50; ++f) EXPECT_FALSE(records[f]["camera"]["valid"].get<bool>()) << "frame " << f;
  int valid_after = 0;
  for (int f = 50; f < 80; ++f) valid_after += records[f]["camera"]["valid"].get<bool>();
  EXPECT_GE(valid_after, 20);
  const std::string events = ReadTextFile((out / "events.jsonl").string());
  EXPECT_TRUE(events.find("\"relocalization\"") != std::string::npos ||
              events.find("\"new_map\"") != std::string::npos);
}

// desk_loop with frames 20-40 black and relocalisation in other maps off: tracking is lost,
// a new map starts after the loss and merges into the first one when it sees its places
// again. The merge must not fail (a point whose reference keyframe was culled made
// Map::Absorb throw), and the frame at the merge
// belongs to the surviving map with its pose (it was left with the merged-away map's id,
// valid: false and reason "ok").
TEST(OrbRun, AMapMadeAfterALossMergesBack) {
  const fs::path rec = Temp("merge_rec"), out = Temp("merge_out");
  ASSERT_EQ(Monotag("synth --scenario desk_loop --frames 60 --out " + rec.string() + " --force"), 0);
  e2e::BlackenFrames(rec, 20, 41);
  ASSERT_EQ(Monotag("run " + rec.string() + " --mode orb --out " + out.string() +
                    " --force --set tracker.relocalization_other_map_places=0"),
            0);
  const nlohmann::json summary = e2e::ReadJson(out / "summary.json");
  EXPECT_EQ(summary["events"].value("map_merge", 0), 1);
  EXPECT_FALSE(summary["invalid_reasons"].contains("ok"));
  std::set<std::string> live;
  for (const auto& map : summary["maps"]) live.insert(map["map_id"].get<std::string>());
  for (const auto& record : e2e::ReadJsonLines(out / "frames.jsonl")) {
    const nlohmann::json& camera = record["camera"];
    const int frame = record["frame"];
    EXPECT_EQ(camera["valid"].get<bool>(), camera["reason"] == "ok") << "frame " << frame;
    if (!camera["map_id"].is_null()) {
      EXPECT_TRUE(live.count(camera["map_id"])) << "frame " << frame;
    }
    if (frame >= 20 && frame <= 40) {
      EXPECT_FALSE(camera["valid"].get<bool>()) << "frame " << frame;
    }
  }
}

// The same loss with the defaults: longer than tracker.max_lost_frames, so tracking gave the
// map up, but the first frames after the blank are relocalised in it by place recognition
// before any new map starts: one map, and the frames after the blank in it.
TEST(OrbRun, ALongLossResumesInTheMapItLeft) {
  const fs::path rec = Temp("resume_rec"), out = Temp("resume_out");
  ASSERT_EQ(Monotag("synth --scenario desk_loop --frames 60 --out " + rec.string() + " --force"), 0);
  e2e::BlackenFrames(rec, 20, 41);
  ASSERT_EQ(Monotag("run " + rec.string() + " --mode orb --out " + out.string() + " --force"), 0);
  const nlohmann::json summary = e2e::ReadJson(out / "summary.json");
  EXPECT_EQ(summary["events"].value("new_map", 0), 0);
  EXPECT_EQ(summary["events"].value("map_merge", 0), 0);
  EXPECT_GE(summary["events"].value("lost", 0), 1);
  EXPECT_GE(summary["events"].value("relocalization", 0), 1);
  ASSERT_EQ(summary["maps"].size(), 1u);
  int after = 0;
  for (const auto& record : e2e::ReadJsonLines(out / "frames.jsonl")) {
    const int frame = record["frame"];
    const nlohmann::json& camera = record["camera"];
    if (frame >= 20 && frame <= 40) {
      EXPECT_FALSE(camera["valid"].get<bool>()) << "frame " << frame;
    }
    if (frame > 40 && camera["valid"].get<bool>()) {
      EXPECT_EQ(camera["map_id"], "map_0") << "frame " << frame;
      ++after;
    }
  }
  EXPECT_GE(after, 17);  // of 19
}

// A cut back to where the recording started (room_loop's first 8 s, a blank, then its frames
// 8-67 again): the most recent keyframes look at other walls, so relocalisation must find
// the old place by place recognition; the same images then get the poses they had.
TEST(OrbRun, ACutBackToAnOldPlaceIsRelocalisedByPlaceRecognition) {
  const fs::path walk = Temp("cut_walk"), rec = Temp("cut_rec"), out = Temp("cut_out"), recent = Temp("cut_recent");
  ASSERT_EQ(Monotag("synth --scenario room_loop --frames 240 --out " + walk.string() + " --force"), 0);
  std::vector<int> sources;
  for (int f = 0; f < 240; ++f) sources.push_back(f);
  sources.insert(sources.end(), 10, -1);  // blank
  for (int f = 8; f < 68; ++f) sources.push_back(f);
  e2e::SplicedRecording(walk, rec, sources);

  ASSERT_EQ(Monotag("run " + rec.string() + " --mode orb --out " + out.string() + " --force"), 0);
  const std::string events = ReadTextFile((out / "events.jsonl").string());
  EXPECT_NE(events.find("\"relocalization\""), std::string::npos);
  EXPECT_EQ(events.find("\"new_map\""), std::string::npos);
  std::map<int, Eigen::Vector3d> centre;
  for (const nlohmann::json& record : e2e::ReadJsonLines(out / "frames.jsonl"))
    if (record["camera"]["valid"].get<bool>()) {
      const auto& t = record["camera"]["world_from_camera"]["t_m"];
      centre[record["frame"].get<int>()] = Eigen::Vector3d(t[0].get<double>(), t[1].get<double>(), t[2].get<double>());
    }
  double extent = 0.0, worst = 0.0;
  int again = 0;
  for (const auto& [f, c] : centre)
    if (f < 240) extent = std::max(extent, (c - centre.begin()->second).norm());
  for (int i = 0; i < 60; ++i) {
    if (!centre.count(250 + i) || !centre.count(8 + i)) continue;
    ++again;
    worst = std::max(worst, (centre.at(250 + i) - centre.at(8 + i)).norm());
  }
  std::printf("after the cut: %d of 60 frames valid, worst distance to the same image's first pose %.3f %% of %.2f\n",
              again, 100 * worst / extent, extent);
  EXPECT_GE(again, 57);
  EXPECT_LT(worst, 0.01 * extent);

  // The recent keyframes alone cannot place it: the tracker starts a new map instead.
  ASSERT_EQ(Monotag("run " + rec.string() + " --mode orb --out " + recent.string() +
                    " --force --set tracker.relocalization_places=0 --set tracker.relocalization_other_map_places=0"),
            0);
  EXPECT_NE(ReadTextFile((recent / "events.jsonl").string()).find("\"new_map\""), std::string::npos);
}

// EuRoC V1_01's first 4.5 s (every 5th frame): the camera moves < 4 mm. No parallax: no pose at all, and the
// summary says why.
TEST(OrbRun, StationaryEurocStartPublishesNoPose) {
  const std::string path = std::string(MONOTAG_DATA_DIR) + "/euroc_v101_micro";
  const fs::path out = Temp("euroc");
  ASSERT_EQ(Monotag("run " + path + " --mode orb --out " + out.string() + " --force"), 0);
  const nlohmann::json summary = nlohmann::json::parse(ReadTextFile((out / "summary.json").string()));
  EXPECT_EQ(summary["frames"], 19);
  EXPECT_EQ(summary["valid_frames"], 0);
  EXPECT_NE(summary["no_pose_because"].get<std::string>().find("parallax"), std::string::npos);
}

// A walk around a room back to its start: the loop is found by place recognition, verified
// and closed (events), and the closed trajectory is more accurate than the open one.
TEST(OrbRun, RoomLoopIsClosedAndImprovesTheTrajectory) {
  const fs::path rec = Temp("room_rec"), closed = Temp("room_closed"), open = Temp("room_open");
  ASSERT_EQ(Monotag("synth --scenario room_loop --out " + rec.string() + " --force"), 0);
  ASSERT_EQ(Monotag("run " + rec.string() + " --mode orb --out " + closed.string() + " --force"), 0);
  ASSERT_EQ(Monotag("run " + rec.string() + " --mode orb --out " + open.string() +
                    " --force --set tracker.loop_closure=false"),
            0);
  const Trajectory truth = ReadTumTrajectory((rec / "gt" / "camera.tum").string());
  const eval::EvalReport with_loop = eval::Evaluate(eval::ReadEstimate(closed.string()), truth, {});
  const eval::EvalReport without = eval::Evaluate(eval::ReadEstimate(open.string()), truth, {});
  ASSERT_EQ(with_loop.maps.size(), 1u);
  ASSERT_EQ(without.maps.size(), 1u);
  std::printf("room_loop orb: Sim(3) ATE %.2f mm with loop closure, %.2f mm without\n",
              with_loop.maps[0].ate_rmse_m * 1000, without.maps[0].ate_rmse_m * 1000);
  EXPECT_LT(with_loop.maps[0].ate_rmse_m, without.maps[0].ate_rmse_m);
  const std::string events = ReadTextFile((closed / "events.jsonl").string());
  EXPECT_NE(events.find("\"loop_accepted\""), std::string::npos);
  EXPECT_EQ(ReadTextFile((open / "events.jsonl").string()).find("loop_"), std::string::npos);
}

}  // namespace
}  // namespace monotag
