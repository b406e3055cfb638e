// Wrist constellations per frame (mode full and mode markers) on wrist_dynamic: the moving
// constellation's camera_from_body against the renderer's truth, its world_from_body only
// with a metric camera pose and consistent with the truth up to the world's choice, the
// per-constellation TUM file and the summary's yields; never an anchor, never a pose
// without its markers.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "e2e_support.h"
#include "monotag/core/angles.h"
#include "monotag/core/json_geometry.h"
#include "monotag/core/trajectory.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;
using e2e::Monotag;

fs::path Temp(const std::string& name) { return e2e::TempPath("monotag_wrist_", name); }

std::map<TimestampNs, Rigid3d> ByTime(const Trajectory& trajectory) {
  std::map<TimestampNs, Rigid3d> poses;
  for (const StampedPose& p : trajectory) poses[p.timestamp_ns] = p.world_from_body;
  return poses;
}

double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values.empty() ? 1e9 : values[values.size() / 2];
}

class WristRun : public ::testing::TestWithParam<std::string> {};

TEST_P(WristRun, TheMovingConstellationIsMeasuredAndPlacedInTheWorld) {
  const std::string mode = GetParam();
  const fs::path rec = Temp("rec_" + mode), out = Temp("out_" + mode);
  ASSERT_EQ(Monotag("synth --scenario wrist_dynamic --frames 120 --out " + rec.string() + " --force"), 0);
  ASSERT_EQ(Monotag("run " + rec.string() + " --mode " + mode + " --out " + out.string() + " --force"), 0);
  const auto camera_truth = ByTime(ReadTumTrajectory((rec / "gt" / "camera.tum").string()));
  const auto body_truth = ByTime(ReadTumTrajectory((rec / "gt" / "right.tum").string()));

  std::vector<double> position_mm, rotation_deg;
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> world_positions;  // estimate, truth
  int measured = 0, in_world = 0, seen = 0, reevaluated = 0;
  for (const nlohmann::json& record : e2e::ReadJsonLines(out / "frames.jsonl")) {
    ASSERT_TRUE(record["wrists"].contains("right"));
    const nlohmann::json& wrist = record["wrists"]["right"];
    const TimestampNs t = SecondsToNs(record["timestamp_s"].get<double>());
    bool any_marker = false;
    for (const auto& m : record["markers"]) {
      const bool of_the_wrist = m["id"].get<int>() >= 20 && m["id"].get<int>() <= 24;
      if (of_the_wrist) {
        EXPECT_EQ(m["role"], "wrist");
      }
      any_marker = any_marker || of_the_wrist;
    }
    seen += any_marker;
    if (!wrist["valid"].get<bool>()) {
      EXPECT_TRUE(wrist["camera_from_body"].is_null());
      EXPECT_TRUE(wrist["world_from_body"].is_null());
      if (!any_marker) {
        EXPECT_EQ(wrist["reason"], "not_seen");
      }
      continue;
    }
    ++measured;
    EXPECT_TRUE(any_marker) << "a wrist pose without its markers";
    EXPECT_FALSE(wrist["marker_ids"].empty());
    const Rigid3d camera_from_body = PoseFromJson(wrist["camera_from_body"], "wrist");
    const Rigid3d truth = camera_truth.at(t).Inverse() * body_truth.at(t);
    position_mm.push_back(1000 * (camera_from_body.translation - truth.translation).norm());
    rotation_deg.push_back(RotationAngleBetween(camera_from_body.rotation, truth.rotation) * kRadToDeg);
    if (wrist["source"] == "short-gap-reevaluated") {
      // One marker whose branch a nearby measured pose picked: the right branch.
      ++reevaluated;
      EXPECT_EQ(wrist["marker_ids"].size(), 1u);
      EXPECT_LE(position_mm.back(), 3.0) << "frame " << record["frame"];
      EXPECT_LE(rotation_deg.back(), 2.0) << "frame " << record["frame"];
    } else {
      EXPECT_EQ(wrist["source"], "measured");
    }
    if (wrist["world_from_body"].is_null()) {
      EXPECT_FALSE(record["camera"]["valid"].get<bool>() && record["camera"]["metric_state"] == "metric");
      continue;
    }
    ++in_world;
    EXPECT_TRUE(record["camera"]["valid"].get<bool>());
    world_positions.push_back({PoseFromJson(wrist["world_from_body"], "wrist").translation, body_truth.at(t).translation});
  }
  std::printf("%s: right wrist seen in %d frames, measured in %d, in the world in %d; camera_from_body median %.2f mm / %.2f deg\n",
              mode.c_str(), seen, measured, in_world, Median(position_mm), Median(rotation_deg));
  EXPECT_GE(reevaluated, 1);
  EXPECT_GE(measured, 0.8 * seen);
  EXPECT_GE(in_world, 0.95 * measured);
  EXPECT_LE(Median(position_mm), 3.0);
  EXPECT_LE(Median(rotation_deg), 1.0);
  // The world is the run's own (anchor-defined) frame: distances between the wrist's
  // positions at two times do not depend on it.
  std::vector<double> distance_error_mm;
  for (size_t i = 0; i + 10 < world_positions.size(); i += 5) {
    const auto& a = world_positions[i];
    const auto& b = world_positions[i + 10];
    distance_error_mm.push_back(1000 * std::abs((a.first - b.first).norm() - (a.second - b.second).norm()));
  }
  ASSERT_GE(distance_error_mm.size(), 5u);
  EXPECT_LE(Median(distance_error_mm), 4.0);

  const nlohmann::json summary = e2e::ReadJson(out / "summary.json");
  EXPECT_EQ(summary["wrists"]["right"]["frames_measured"], measured);
  EXPECT_EQ(summary["wrists"]["right"]["frames_in_world"], in_world);
  EXPECT_EQ(summary["wrists"]["right"]["frames_seen"], seen);
  const Trajectory tum = ReadTumTrajectory((out / "maps" / "map_0.right.tum").string());
  EXPECT_EQ(static_cast<int>(tum.size()), in_world);
}

INSTANTIATE_TEST_SUITE_P(Modes, WristRun, ::testing::Values("full", "markers"));

}  // namespace
}  // namespace monotag
