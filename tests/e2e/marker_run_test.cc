// End to end: `monotag synth` then `monotag run --mode markers`, checked against the
// renderer's ground truth; and the real aruco_single video.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include <Eigen/Eigenvalues>

#include "e2e_support.h"
#include "monotag/core/file_io.h"
#include "monotag/core/json_geometry.h"
#include "monotag/core/trajectory.h"
#include "monotag/eval/evaluate.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;

const std::string kData = MONOTAG_DATA_DIR;

using e2e::Monotag;

fs::path Temp(const std::string& name) { return fs::temp_directory_path() / ("monotag_e2e_" + name); }

using e2e::ReadJson;

TEST(MarkerRun, DeskLoopIsMetricToMillimetresAndDeterministic) {
  const fs::path rec = Temp("desk_rec"), out = Temp("desk_out"), again = Temp("desk_again");
  ASSERT_EQ(Monotag("synth --scenario desk_loop --frames 90 --out " + rec.string() + " --force"), 0);
  ASSERT_EQ(Monotag("run " + rec.string() + " --mode markers --out " + out.string() + " --force"), 0);
  const eval::EvalReport report =
      eval::Evaluate(eval::ReadEstimate(out.string()), ReadTumTrajectory((rec / "gt" / "camera.tum").string()), {});
  ASSERT_EQ(report.maps.size(), 1u);
  const eval::MapReport& map = report.maps[0];
  std::printf("desk_loop marker-only: ATE %.2f mm, coverage %.3f, Sim(3) scale %.5f\n", map.ate_rmse_m * 1000,
              map.coverage, map.sim3_scale);
  EXPECT_LE(map.ate_rmse_m, 0.005);
  EXPECT_NEAR(map.sim3_scale, 1.0, 0.005);
  const nlohmann::json summary = ReadJson(out / "summary.json");
  EXPECT_EQ(summary["frames"], 90);
  // Coverage equals the frames with an admitted marker minus the vetoed ones.
  EXPECT_EQ(summary["valid_frames"].get<int>(),
            summary["frames_with_admitted_marker"].get<int>() - summary["vetoed_frames"].get<int>());
  EXPECT_EQ(report.total_frames, 90);
  EXPECT_TRUE(fs::exists(out / "marker_map.json"));
  EXPECT_TRUE(fs::exists(out / "effective_config.json"));
  EXPECT_TRUE(fs::exists(out / "maps" / "map_0.tum"));

  // Same input, config and threads: the same bytes.
  ASSERT_EQ(Monotag("run " + rec.string() + " --mode markers --out " + again.string() + " --force"), 0);
  EXPECT_TRUE(ReadTextFile((out / "frames.jsonl").string()) == ReadTextFile((again / "frames.jsonl").string()));
  EXPECT_TRUE(ReadTextFile((out / "marker_map.json").string()) == ReadTextFile((again / "marker_map.json").string()));

  // A rerun into the same folder reuses every frame's observations and gives the same bytes;
  // a changed admission setting invalidates the cache.
  const std::string first = ReadTextFile((out / "frames.jsonl").string());
  ASSERT_EQ(Monotag("run " + rec.string() + " --mode markers --out " + out.string() + " --force"), 0);
  EXPECT_EQ(ReadJson(out / "summary.json")["observation_cache"]["reused_frames"], 90);
  EXPECT_TRUE(ReadTextFile((out / "frames.jsonl").string()) == first);
  ASSERT_EQ(Monotag("run " + rec.string() + " --mode markers --out " + out.string() +
                    " --force --set admission.min_contrast=30"),
            0);
  EXPECT_EQ(ReadJson(out / "summary.json")["observation_cache"]["reused_frames"], 0);

  // The marker map matches the true layout: the distance between the two markers.
  const nlohmann::json gt = ReadJson(rec / "gt" / "markers.json");
  const nlohmann::json markers = ReadJson(out / "marker_map.json")["maps"][0]["markers"];
  auto centre = [](const nlohmann::json& m) {
    const auto& t = m["world_from_marker"]["t_m"];
    return Eigen::Vector3d(t[0], t[1], t[2]);
  };
  const double estimated = (centre(markers[0]) - centre(markers[1])).norm();
  const double truth = (centre(gt["markers"][0]) - centre(gt["markers"][1])).norm();
  EXPECT_NEAR(estimated, truth, 0.001);
}

// Two desk markers declared as one rigid board with their true layout: the map keeps the
// layout exactly, and the trajectory stays metric.
TEST(MarkerRun, RigidBoardKeepsItsLayout) {
  const fs::path rec = Temp("board_rec"), out = Temp("board_out");
  ASSERT_EQ(Monotag("synth --scenario desk_loop --frames 40 --out " + rec.string() + " --force"), 0);
  const nlohmann::json gt = ReadJson(rec / "gt" / "markers.json");
  const Rigid3d world_from_0 = PoseFromJson(gt["markers"][0]["world_from_marker"], "gt");
  const Rigid3d world_from_1 = PoseFromJson(gt["markers"][1]["world_from_marker"], "gt");
  const nlohmann::json layout = {
      {"schema", "monotag.board/1"},
      {"name", "desk"},
      {"markers",
       {{{"id", 0}, {"side_m", 0.048}, {"board_from_marker", PoseToJson(Rigid3d())}},
        {{"id", 1}, {"side_m", 0.048}, {"board_from_marker", PoseToJson(world_from_0.Inverse() * world_from_1)}}}}};
  WriteFileAtomically((rec / "desk_board.json").string(), layout.dump());
  WriteFileAtomically((rec / "board_markers.json").string(),
                      nlohmann::json({{"schema", "monotag.markers/1"}, {"dictionary", "DICT_4X4_50"},
                                      {"boards", {{{"name", "desk"}, {"layout", "desk_board.json"}}}}})
                          .dump());
  ASSERT_EQ(Monotag("run " + rec.string() + " --mode markers --markers " + (rec / "board_markers.json").string() + " --out " +
                    out.string() + " --force"),
            0);
  const nlohmann::json map_json = ReadJson(out / "marker_map.json");
  const auto& markers = map_json["maps"][0]["markers"];
  ASSERT_EQ(markers.size(), 2u);
  const Rigid3d m0 = PoseFromJson(markers[0]["world_from_marker"], "m0");
  const Rigid3d m1 = PoseFromJson(markers[1]["world_from_marker"], "m1");
  const Rigid3d estimated = m0.Inverse() * m1, truth = world_from_0.Inverse() * world_from_1;
  EXPECT_LT((estimated.translation - truth.translation).norm(), 1e-6);
  EXPECT_LT(RotationAngleBetween(estimated.rotation, truth.rotation), 1e-6);
  const eval::EvalReport report =
      eval::Evaluate(eval::ReadEstimate(out.string()), ReadTumTrajectory((rec / "gt" / "camera.tum").string()), {});
  EXPECT_LE(report.maps[0].ate_rmse_m, 0.005);
}

TEST(MarkerRun, RefusesToOverwriteAndExplainsBadInput) {
  const fs::path rec = Temp("small_rec");
  ASSERT_EQ(Monotag("synth --scenario desk_loop --frames 5 --out " + rec.string() + " --force"), 0);
  const fs::path out = Temp("overwrite");
  fs::create_directories(out);
  WriteFileAtomically((out / "keep.txt").string(), "x");
  EXPECT_EQ(Monotag("run " + rec.string() + " --out " + out.string()), 3);
  EXPECT_TRUE(fs::exists(out / "keep.txt"));
  EXPECT_EQ(Monotag("run " + rec.string() + " --out " + Temp("bad_mode").string() + " --mode fusion --force"), 2);
  EXPECT_EQ(Monotag("run " + rec.string() + " --out " + Temp("bad_set").string() + " --set aruco.nonsense=1 --force"), 2);
  EXPECT_EQ(Monotag("run /nonexistent/recording --out " + Temp("missing").string() + " --force"), 3);
  EXPECT_EQ(Monotag("run"), 2);

  // A truncated observation cache (an interrupted write) is used up to where it parses.
  const fs::path cached = Temp("truncated");
  ASSERT_EQ(Monotag("run " + rec.string() + " --mode markers --out " + cached.string() + " --force"), 0);
  std::string observations = ReadTextFile((cached / "observations.jsonl").string());
  observations.resize(observations.size() - observations.size() / 10);
  WriteFileAtomically((cached / "observations.jsonl").string(), observations);
  ASSERT_EQ(Monotag("run " + rec.string() + " --mode markers --out " + cached.string() + " --force"), 0);
  EXPECT_EQ(ReadJson(cached / "summary.json")["observation_cache"]["reused_frames"], 4);
}

TEST(Detect, BadInputIsRefusedAndNothingIsOverwritten) {
  const fs::path rec = Temp("detect_rec");
  ASSERT_EQ(Monotag("synth --scenario desk_loop --frames 2 --out " + rec.string() + " --force"), 0);
  const fs::path json = Temp("detect.json");
  WriteFileAtomically(json.string(), "keep");
  EXPECT_EQ(Monotag("detect " + rec.string() + " --json " + json.string()), 3);  // exists, no --force
  EXPECT_EQ(ReadTextFile(json.string()), "keep");
  const std::string image = (rec / "images" / "000000.png").string();
  EXPECT_EQ(Monotag("detect " + image + " --markers " + (rec / "markers.json").string() + " --json " +
                    Temp("detect2.json").string() + " --force"),
            2);  // admission needs a camera
  EXPECT_FALSE(fs::exists(Temp("detect2.json")));
  EXPECT_EQ(Monotag("detect " + image + " --detector ouija --json " + Temp("detect3.json").string()), 2);
  EXPECT_EQ(Monotag("detect /nonexistent.png --json " + Temp("detect4.json").string()), 3);
  // With the recording's own camera and markers, detections are admitted.
  ASSERT_EQ(Monotag("detect " + rec.string() + " --json " + json.string() + " --force"), 0);
  const nlohmann::json det = ReadJson(json);
  ASSERT_EQ(det["frames"].size(), 2u);
  EXPECT_TRUE(det["frames"][0]["detections"][0].contains("ambiguity"));
}

TEST(MarkerRun, RealArucoVideoGivesACoplanarSheet) {
  const std::string dir = kData + "/aruco_single";
  const fs::path out = Temp("aruco_out");
  ASSERT_EQ(Monotag("run " + dir + "/video.avi --mode markers --calib " + dir + "/intrinsics.yml --markers " +
                    MONOTAG_SOURCE_DIR + "/data/aruco_single/markers.json --out " + out.string() + " --force"),
            0);
  const nlohmann::json map = ReadJson(out / "marker_map.json")["maps"];
  ASSERT_EQ(map.size(), 1u);
  ASSERT_EQ(map[0]["markers"].size(), 6u);
  std::vector<Eigen::Vector3d> corners;
  for (const auto& m : map[0]["markers"])
    for (const auto& c : m["corners_world_m"]) corners.emplace_back(c[0], c[1], c[2]);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& c : corners) mean += c / static_cast<double>(corners.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& c : corners) scatter += (c - mean) * (c - mean).transpose();
  const double plane_rms = std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvalues()(0) / corners.size());
  const nlohmann::json summary = ReadJson(out / "summary.json");
  std::printf("aruco_single: %d/%d frames valid, plane RMS %.3f mm, BA RMS %.3f px\n", summary["valid_frames"].get<int>(),
              summary["frames"].get<int>(), plane_rms * 1000, summary["bundle"]["final_rms_px"].get<double>());
  EXPECT_LE(plane_rms, 0.002);
  EXPECT_GE(summary["valid_frames"].get<int>(), 0.95 * summary["frames_with_admitted_marker"].get<int>());

  // A frame range keeps its input frames only, and a bad range is refused.
  const std::string common = " --mode markers --calib " + dir + "/intrinsics.yml --markers " + MONOTAG_SOURCE_DIR +
                             "/data/aruco_single/markers.json --force";
  const fs::path first = Temp("aruco_first");
  ASSERT_EQ(Monotag("run " + dir + "/video.avi --frames 0:72 --out " + first.string() + common), 0);
  EXPECT_EQ(ReadJson(first / "summary.json")["frames"], 72);
  EXPECT_EQ(Monotag("run " + dir + "/video.avi --frames 9:3 --out " + Temp("bad_range").string() + common), 2);
}

}  // namespace
}  // namespace monotag
