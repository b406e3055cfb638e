// End to end: `monotag run` in mode full (marker-aided metric SLAM) on rendered recordings.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>

#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "e2e_support.h"
#include "monotag/core/file_io.h"
#include "monotag/core/trajectory.h"
#include "monotag/eval/evaluate.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;

using e2e::Monotag;
using e2e::ReadJson;
fs::path Temp(const std::string& name) { return e2e::TempPath("monotag_full_", name); }
std::vector<nlohmann::json> ReadLines(const fs::path& path) { return e2e::ReadJsonLines(path); }

bool HasEvent(const fs::path& out, const std::string& type) {
  for (const auto& e : ReadLines(out / "events.jsonl"))
    if (e["type"] == type) return true;
  return false;
}

// Issue 5 on desk_loop: metric from the first admitted marker (marker-seeded), SE(3) ATE
// without any scale fitted <= 1 cm, >= 98 % valid frames, scale within 0.5 % of 1.
TEST(FullRun, DeskLoopIsMetricFromTheFirstMarker) {
  const fs::path rec = Temp("desk_rec"), out = Temp("desk_out"), again = Temp("desk_again");
  ASSERT_EQ(Monotag("synth --scenario desk_loop --frames 150 --out " + rec.string() + " --force"), 0);
  ASSERT_EQ(Monotag("run " + rec.string() + " --out " + out.string() + " --force"), 0);
  const eval::EvalReport report =
      eval::Evaluate(eval::ReadEstimate(out.string()), ReadTumTrajectory((rec / "gt" / "camera.tum").string()), {});
  ASSERT_EQ(report.maps.size(), 1u);
  const eval::MapReport& map = report.maps[0];
  const nlohmann::json summary = ReadJson(out / "summary.json");
  std::printf("desk_loop full: %d of 150 frames, SE(3) ATE %.2f mm, Sim(3) scale %.4f\n", map.frames,
              map.ate_rmse_m * 1000, map.sim3_scale);
  EXPECT_EQ(map.align, "se3");
  EXPECT_LE(map.ate_rmse_m, 0.01);
  EXPECT_NEAR(map.sim3_scale, 1.0, 0.005);
  EXPECT_GE(summary["valid_fraction_after_first_marker"].get<double>(), 0.98);
  EXPECT_GT(summary["valid_fraction_by_source"]["marker+orb"].get<double>(), 0.5);
  EXPECT_TRUE(HasEvent(out, "initialization"));
  EXPECT_TRUE(HasEvent(out, "anchor_registration"));
  for (const auto& frame : ReadLines(out / "frames.jsonl")) {
    if (!frame["camera"]["valid"]) continue;
    EXPECT_EQ(frame["camera"]["metric_state"], "metric");
    EXPECT_NE(frame["camera"]["anchor_consistency"]["status"], "conflict");
  }
  // The second anchor is registered, never merely assumed.
  const nlohmann::json markers = ReadJson(out / "marker_map.json")["maps"][0]["markers"];
  ASSERT_EQ(markers.size(), 2u);
  for (const auto& m : markers) EXPECT_EQ(m["state"], "registered");
  ASSERT_EQ(Monotag("run " + rec.string() + " --frames 0:60 --out " + again.string() + " --force"), 0);
  const fs::path third = Temp("desk_third");
  ASSERT_EQ(Monotag("run " + rec.string() + " --frames 0:60 --out " + third.string() + " --force"), 0);
  EXPECT_TRUE(ReadTextFile((again / "frames.jsonl").string()) == ReadTextFile((third / "frames.jsonl").string()));
  // The front end running ahead on a second thread changes nothing.
  const fs::path inline_front_end = Temp("desk_one_thread");
  ASSERT_EQ(Monotag("run " + rec.string() + " --frames 0:60 --threads 1 --out " + inline_front_end.string() + " --force"),
            0);
  EXPECT_TRUE(ReadTextFile((again / "frames.jsonl").string()) ==
              ReadTextFile((inline_front_end / "frames.jsonl").string()));
}

// Without a seed (the seeding gate made unreachable) the map starts at arbitrary scale and
// becomes metric by metricisation; the frames captured before it are metric in the end.
TEST(FullRun, ArbitraryMapIsMetricisedAndEarlierFramesFollow) {
  const fs::path rec = Temp("metricise_rec"), out = Temp("metricise_out");
  ASSERT_EQ(Monotag("synth --scenario desk_loop --frames 120 --out " + rec.string() + " --force"), 0);
  ASSERT_EQ(Monotag("run " + rec.string() + " --out " + out.string() + " --force --set metric.seed_min_side_px=1e9"), 0);
  EXPECT_TRUE(HasEvent(out, "metricisation"));
  const eval::EvalReport report =
      eval::Evaluate(eval::ReadEstimate(out.string()), ReadTumTrajectory((rec / "gt" / "camera.tum").string()), {});
  ASSERT_EQ(report.maps.size(), 1u);
  std::printf("desk_loop metricised: %d of 120 frames, SE(3) ATE %.2f mm, Sim(3) scale %.4f\n", report.maps[0].frames,
              report.maps[0].ate_rmse_m * 1000, report.maps[0].sim3_scale);
  EXPECT_LE(report.maps[0].ate_rmse_m, 0.01);
  EXPECT_NEAR(report.maps[0].sim3_scale, 1.0, 0.01);
  EXPECT_GT(ReadJson(out / "summary.json")["metric_recovered_later"].get<int>(), 0);
}

// One small marker, first seen obliquely (resolved), then fronto-parallel (IPPE-ambiguous,
// unresolved) for most of the run: the published camera never steps further than the true
// camera by more than 5 mm between consecutive frames (issue 5), and from the ambiguous view
// alone nothing is published.
TEST(FullRun, AmbiguousSmallMarkerNeverMakesThePoseJump) {
  const fs::path scene_path = Temp("fronto_scene.json"), rec = Temp("fronto_rec"), out = Temp("fronto_out");
  const fs::path desk_scene = Temp("desk_scene.json");
  ASSERT_EQ(std::system((std::string(MONOTAG_BINARY) + " synth --scenario desk_loop --print-scene > " +
                         desk_scene.string()).c_str()),
            0);
  nlohmann::json scene = ReadJson(desk_scene);
  const double c = std::sqrt(0.5);  // the marker faces -y, towards the camera
  scene["markers"] = {{{"id", 0}, {"side_m", 0.048},
                       {"world_from_marker", {{"q_wxyz", {c, c, 0, 0}}, {"t_m", {0.0, 1.0, 1.25}}}}}};
  const nlohmann::json look = {0.0, 1.0, 1.25};
  scene["camera_path"] = {{{"t_s", 0.0}, {"position_m", {-0.3, 0.62, 1.3}}, {"look_at_m", look}},
                          {{"t_s", 1.5}, {"position_m", {-0.2, 0.52, 1.27}}, {"look_at_m", look}},
                          {{"t_s", 2.5}, {"position_m", {0.0, 0.45, 1.25}}, {"look_at_m", look}},
                          {{"t_s", 4.0}, {"position_m", {0.03, 0.46, 1.24}}, {"look_at_m", look}}};
  scene["frames"] = 120;
  WriteFileAtomically(scene_path.string(), scene.dump());
  ASSERT_EQ(Monotag("synth --scene " + scene_path.string() + " --out " + rec.string() + " --force"), 0);
  ASSERT_EQ(Monotag("run " + rec.string() + " --out " + out.string() + " --force"), 0);
  int unresolved_frames = 0;
  for (const auto& frame : ReadLines(out / "frames.jsonl"))
    for (const auto& m : frame["markers"]) unresolved_frames += m["ambiguity"] == "unresolved";
  EXPECT_GT(unresolved_frames, 40);  // the scene does exercise the ambiguity
  const Trajectory truth = ReadTumTrajectory((rec / "gt" / "camera.tum").string());
  const Trajectory estimate = ReadTumTrajectory((out / "maps" / "map_0.tum").string());
  std::map<TimestampNs, Eigen::Vector3d> true_centre;
  for (const auto& p : truth) true_centre[p.timestamp_ns] = p.world_from_body.translation;
  ASSERT_GT(estimate.size(), 60u);
  double worst_excess = 0.0;
  for (size_t i = 1; i < estimate.size(); ++i) {
    const auto a = true_centre.find(estimate[i - 1].timestamp_ns), b = true_centre.find(estimate[i].timestamp_ns);
    ASSERT_TRUE(a != true_centre.end() && b != true_centre.end());
    const double step = (estimate[i].world_from_body.translation - estimate[i - 1].world_from_body.translation).norm();
    worst_excess = std::max(worst_excess, step - (b->second - a->second).norm());
  }
  std::printf("fronto-parallel marker: %zu frames published, worst step excess %.2f mm\n", estimate.size(),
              worst_excess * 1000);
  EXPECT_LE(worst_excess, 0.005);

  // The fronto-parallel part alone: the marker is unresolved, so it seeds nothing.
  const fs::path alone = Temp("fronto_alone");
  ASSERT_EQ(Monotag("run " + rec.string() + " --frames 80: --out " + alone.string() + " --force"), 0);
  EXPECT_EQ(ReadJson(alone / "summary.json")["valid_frames"], 0);
}

// A map that never sees an anchor has no scale: nothing is published and the summary says why.
// The transition-map rule (docs/method.md): an ORB map started on the walk between the
// stations sees station B's anchors but cannot become metric (the metricisation gate is set
// out of reach); after 2 s of strong anchor evidence a marker-seeded metric map starts and
// publishes metric poses, while the arbitrary map is kept (and not published). Its frames
// that saw the anchors get their poses from the metric map's anchors in the final pass.
TEST(FullRun, AnchorsWithoutVisualScaleStartATransitionMap) {
  const fs::path rec = Temp("transition_rec"), out = Temp("transition_out");
  ASSERT_EQ(Monotag("synth --scenario two_stations --frames 350 --out " + rec.string() + " --force"), 0);
  ASSERT_EQ(Monotag("run " + rec.string() + " --frames 200:350 --out " + out.string() +
                    " --force --set metric.scale_min_translation_m=100"),
            0);
  int transition_frame = -1, first_anchor_frame = -1;
  for (const auto& e : ReadLines(out / "events.jsonl"))
    if (e["type"] == "transition_map" && transition_frame < 0) transition_frame = e["frame"];
  for (const auto& frame : ReadLines(out / "frames.jsonl"))
    for (const auto& m : frame["markers"])
      if (m["accepted"] && first_anchor_frame < 0) first_anchor_frame = frame["frame"];
  std::printf("transition map at frame %d, first accepted anchor at frame %d\n", transition_frame, first_anchor_frame);
  ASSERT_GE(transition_frame, 0);
  ASSERT_GE(first_anchor_frame, 0);
  EXPECT_GE(transition_frame - first_anchor_frame, 60);  // 2 s at 30 fps, not earlier
  for (const auto& frame : ReadLines(out / "frames.jsonl")) {
    const int f = frame["frame"];
    if (f < transition_frame && frame["camera"]["valid"]) {
      // Arbitrary scale: not published as tracked; only as a pose from the final anchors.
      EXPECT_EQ(frame["camera"]["recovered"]["method"], "anchor-pose") << f;
      EXPECT_EQ(frame["camera"]["map_id"], "map_1") << f;
      EXPECT_GE(f, first_anchor_frame) << f;
    }
    if (f == transition_frame) {
      EXPECT_TRUE(frame["camera"]["valid"]);
      EXPECT_EQ(frame["camera"]["metric_state"], "metric");
      EXPECT_EQ(frame["camera"]["map_id"], "map_1");
    }
  }
  const eval::EvalReport report =
      eval::Evaluate(eval::ReadEstimate(out.string()), ReadTumTrajectory((rec / "gt" / "camera.tum").string()), {});
  ASSERT_EQ(report.maps.size(), 1u);
  EXPECT_EQ(report.maps[0].align, "se3");
  EXPECT_LE(report.maps[0].ate_rmse_m, 0.01);
  EXPECT_EQ(ReadJson(out / "summary.json")["num_maps"], 2);  // the arbitrary map is kept
}

// The scale measured by an interval closure event ("... scale S +- SIGMA, reason ...").
double ClosureScale(const nlohmann::json& event) {
  const std::string detail = event["detail"];
  const size_t at = detail.find("scale ");
  return at == std::string::npos ? 0.0 : std::stod(detail.substr(at + 6));
}

// Issue 5: the low-parallax walk from A to B drifts in scale; the interval closure at B
// measures it (the same measurement whether re-anchoring is enabled or not) and re-anchoring
// corrects it. The final accuracy of the two runs is printed, not compared: after the final
// bundle adjustment they differ by a few millimetres either way over seeds (RESULTS.md).
TEST(FullRun, LowParallaxWalkIsReanchoredAtTheSecondStation) {
  const fs::path rec = Temp("lowparallax_rec");
  ASSERT_EQ(Monotag("synth --scenario two_stations_low_parallax --frames 345 --out " + rec.string() + " --force"), 0);
  std::map<std::string, eval::MapReport> maps;
  std::map<std::string, double> scales;
  for (const std::string mode : {"on", "off"}) {
    const fs::path out = Temp("lowparallax_" + mode);
    ASSERT_EQ(Monotag("run " + rec.string() + " --out " + out.string() + " --force" +
                      (mode == "off" ? " --set metric.reanchoring=false" : "")),
              0);
    for (const auto& e : ReadLines(out / "events.jsonl")) {
      if (mode == "on") {
        EXPECT_NE(e["type"], "interval_closure") << "the drift at B passes the gate";
        EXPECT_NE(e["type"], "re_anchoring_rolled_back");
      } else {
        EXPECT_NE(e["type"], "re_anchoring");
      }
      if (e["type"] == (mode == "on" ? "re_anchoring" : "interval_closure")) scales[mode] = ClosureScale(e);
    }
    const eval::EvalReport report =
        eval::Evaluate(eval::ReadEstimate(out.string()), ReadTumTrajectory((rec / "gt" / "camera.tum").string()), {});
    ASSERT_EQ(report.maps.size(), 1u);
    maps[mode] = report.maps[0];
  }
  std::printf("low-parallax walk: scale at B %.4f; SE(3) ATE %.2f mm with re-anchoring, %.2f mm without\n",
              scales["on"], maps["on"].ate_rmse_m * 1000, maps["off"].ate_rmse_m * 1000);
  EXPECT_GT(scales["on"], 1.03);
  EXPECT_DOUBLE_EQ(scales["on"], scales["off"]);  // the same measurement, applied or not
  for (const std::string mode : {"on", "off"}) {
    EXPECT_GE(maps[mode].frames, 340) << mode;
    EXPECT_LE(maps[mode].ate_rmse_m, 0.01) << mode;
  }
}

// room_loop starts with two small anchors too weak to seed a map; the two-view start comes
// at frame 5, and the anchors register later. The final pass poses the first frames from
// the registered anchors alone: every frame mode markers publishes, mode full publishes too,
// each recovered camera centre as far from the first tracked one as the truth says (within
// 1 cm; no alignment needed); without the pass they stay invalid.
TEST(FullRun, FramesBeforeTheStartArePosedByTheFinalAnchors) {
  const fs::path rec = Temp("prefix_rec"), full = Temp("prefix_full"), markers = Temp("prefix_markers"),
                 off = Temp("prefix_off");
  ASSERT_EQ(Monotag("synth --scenario room_loop --frames 40 --out " + rec.string() + " --force"), 0);
  ASSERT_EQ(Monotag("run " + rec.string() + " --out " + full.string() + " --force"), 0);
  ASSERT_EQ(Monotag("run " + rec.string() + " --mode markers --out " + markers.string() + " --force"), 0);
  ASSERT_EQ(Monotag("run " + rec.string() + " --set metric.recover_from_anchors=false --set recovery.enabled=false --out " +
                    off.string() + " --force"),
            0);
  const auto valid_frames = [](const fs::path& out) {
    std::map<int64_t, nlohmann::json> valid;
    for (const auto& r : ReadLines(out / "frames.jsonl"))
      if (r["camera"]["valid"]) valid[r["frame"].get<int64_t>()] = r["camera"];
    return valid;
  };
  const auto in_full = valid_frames(full), in_markers = valid_frames(markers), in_off = valid_frames(off);
  const Trajectory truth = ReadTumTrajectory((rec / "gt" / "camera.tum").string());
  const auto centre = [](const nlohmann::json& camera) {
    const auto& t = camera["world_from_camera"]["t_m"];
    return Eigen::Vector3d(t[0], t[1], t[2]);
  };
  int64_t tracked = -1;  // the first frame posed by forward tracking
  for (const auto& [frame, camera] : in_full)
    if (camera["recovered"].is_null() && tracked < 0) tracked = frame;
  ASSERT_GE(tracked, 0);
  int recovered = 0;
  for (const auto& [frame, camera] : in_markers) EXPECT_TRUE(in_full.count(frame)) << "frame " << frame;
  for (const auto& [frame, camera] : in_full) {
    if (camera["recovered"].is_null()) continue;
    ++recovered;
    EXPECT_EQ(camera["recovered"]["method"], "anchor-pose");
    EXPECT_EQ(camera["source"], "marker");
    EXPECT_FALSE(in_off.count(frame)) << "frame " << frame << " had a pose without the pass";
    const double estimated = (centre(camera) - centre(in_full.at(tracked))).norm();
    const double true_distance =
        (truth[frame].world_from_body.translation - truth[tracked].world_from_body.translation).norm();
    EXPECT_NEAR(estimated, true_distance, 0.01) << "frame " << frame;
  }
  EXPECT_GE(recovered, 4);
  EXPECT_TRUE(HasEvent(full, "recovery"));
}

TEST(FullRun, NoMarkersPublishesNothingAndSaysWhy) {
  const fs::path rec = Temp("nomarkers_rec"), out = Temp("nomarkers_out");
  ASSERT_EQ(Monotag("synth --scenario no_markers --frames 40 --out " + rec.string() + " --force"), 0);
  ASSERT_EQ(Monotag("run " + rec.string() + " --out " + out.string() + " --force"), 0);
  const nlohmann::json summary = ReadJson(out / "summary.json");
  EXPECT_EQ(summary["valid_frames"], 0);
  EXPECT_GT(summary["invalid_reasons"]["map_not_metric"].get<int>(), 0);
  EXPECT_TRUE(summary.contains("no_pose_because"));
  EXPECT_FALSE(fs::exists(out / "maps" / "map_0.tum"));
  const fs::path published = Temp("nomarkers_published");
  ASSERT_EQ(Monotag("run " + rec.string() + " --out " + published.string() + " --force --set output.arbitrary_scale=true"),
            0);
  EXPECT_GT(ReadJson(published / "summary.json")["valid_frames"].get<int>(), 0);
}

// Issue 5 on the real aruco_single video: the metric marker map of the full run is coplanar
// within 2 mm and its mutual marker distances match the marker-only reconstruction's
// within 1 %.
TEST(FullRun, RealArucoVideoMarkerMapMatchesTheMarkerOnlyOne) {
  const std::string dir = std::string(MONOTAG_DATA_DIR) + "/aruco_single";
  const std::string common = " --calib " + dir + "/intrinsics.yml --markers " + MONOTAG_SOURCE_DIR +
                             "/data/aruco_single/markers.json --force";
  const fs::path full = Temp("aruco_full"), markers = Temp("aruco_markers");
  ASSERT_EQ(Monotag("run " + dir + "/video.avi --out " + full.string() + common), 0);
  ASSERT_EQ(Monotag("run " + dir + "/video.avi --mode markers --out " + markers.string() + common), 0);
  auto registered = [](const fs::path& out) {
    std::map<int, std::vector<Eigen::Vector3d>> corners;
    const nlohmann::json map = ReadJson(out / "marker_map.json");  // kept: the loop walks into it
    for (const auto& m : map["maps"][0]["markers"]) {
      if (m["state"] != "registered") continue;
      for (const auto& c : m["corners_world_m"]) corners[m["id"].get<int>()].emplace_back(c[0], c[1], c[2]);
    }
    return corners;
  };
  const auto in_full = registered(full), in_markers = registered(markers);
  ASSERT_EQ(in_full.size(), in_markers.size());
  std::vector<Eigen::Vector3d> all;
  std::map<int, Eigen::Vector3d> centre_full, centre_markers;
  for (const auto& [id, corners] : in_full) {
    ASSERT_TRUE(in_markers.count(id)) << id;
    all.insert(all.end(), corners.begin(), corners.end());
    centre_full[id] = Eigen::Vector3d::Zero();  // Eigen leaves a default vector uninitialised
    for (const auto& c : corners) centre_full[id] += c / 4.0;
    centre_markers[id] = Eigen::Vector3d::Zero();
    for (const auto& c : in_markers.at(id)) centre_markers[id] += c / 4.0;
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& c : all) mean += c / static_cast<double>(all.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& c : all) scatter += (c - mean) * (c - mean).transpose();
  const double plane_rms = std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvalues()(0) / all.size());
  double worst = 0.0;
  for (const auto& [a, ca] : centre_full)
    for (const auto& [b, cb] : centre_full) {
      if (a >= b) continue;
      const double reference = (centre_markers[a] - centre_markers[b]).norm();
      worst = std::max(worst, std::abs((ca - cb).norm() - reference) / reference);
    }
  std::printf("aruco_single full: %zu anchors, plane RMS %.2f mm, worst distance difference %.2f %%\n", in_full.size(),
              plane_rms * 1000, worst * 100);
  EXPECT_LE(plane_rms, 0.002);
  EXPECT_LE(worst, 0.01);
  // The camera: published wherever the anchors or the ORB structure support it, and close
  // to the marker-only trajectory (its own layout from every frame) without a scale fit.
  const nlohmann::json summary = ReadJson(full / "summary.json");
  const eval::EvalReport report = eval::Evaluate(eval::ReadEstimate(full.string()),
                                                 ReadTumTrajectory((markers / "maps" / "map_0.tum").string()), {});
  ASSERT_EQ(report.maps.size(), 1u);
  std::printf("aruco_single full: %d of %d frames, %.2f mm SE(3) RMS against marker-only, max %.2f mm\n",
              summary["valid_frames"].get<int>(), summary["frames"].get<int>(), report.maps[0].ate_rmse_m * 1000,
              report.maps[0].ate_max_m * 1000);
  EXPECT_GE(summary["valid_frames"].get<double>(), 0.95 * summary["frames"].get<double>());
  EXPECT_LE(report.maps[0].ate_rmse_m, 0.01);
  // Every frame mode markers publishes, mode full publishes too (frame 139: its anchors'
  // corners in the full layout at 3.2 px RMS until the one 5.3 px off left the solve).
  std::set<int> published_full;
  for (const auto& r : ReadLines(full / "frames.jsonl"))
    if (r["camera"]["valid"].get<bool>()) published_full.insert(r["frame"].get<int>());
  int published_markers = 0;
  for (const auto& r : ReadLines(markers / "frames.jsonl")) {
    if (!r["camera"]["valid"].get<bool>()) continue;
    ++published_markers;
    EXPECT_TRUE(published_full.count(r["frame"].get<int>())) << "frame " << r["frame"] << " published by markers only";
  }
  EXPECT_GT(published_markers, 130);
}

// room_loop walks around a room and comes back to the desk with the anchors: with place
// recognition off, seeing anchor 0 again after the loop closes it onto the anchor's pose.
TEST(FullRun, RevisitedAnchorClosesTheLoop) {
  const fs::path rec = Temp("room_rec"), out = Temp("room_out");
  ASSERT_EQ(Monotag("synth --scenario room_loop --out " + rec.string() + " --force"), 0);
  ASSERT_EQ(Monotag("run " + rec.string() + " --out " + out.string() + " --force --set tracker.loop_closure=false"), 0);
  int accepted = 0;
  for (const auto& e : ReadLines(out / "events.jsonl")) {
    EXPECT_NE(e["type"], "loop_accepted") << "place-recognition loops are off";
    if (e["type"] != "marker_loop_accepted") continue;
    ++accepted;
    EXPECT_GT(e["frame"].get<int>(), 300) << "the desk is seen again at the end of the walk";
  }
  EXPECT_EQ(accepted, 1);
  const eval::EvalReport report =
      eval::Evaluate(eval::ReadEstimate(out.string()), ReadTumTrajectory((rec / "gt" / "camera.tum").string()), {});
  ASSERT_EQ(report.maps.size(), 1u);
  std::printf("room_loop full, marker loop only: %d frames, SE(3) ATE %.2f mm, max %.2f mm\n", report.maps[0].frames,
              report.maps[0].ate_rmse_m * 1000, report.maps[0].ate_max_m * 1000);
  EXPECT_LE(report.maps[0].ate_rmse_m, 0.01);
}

// Issue 17, marker_board: a close hand-held camera over 18 unsurveyed 34 mm anchors (radtan
// k1 -0.42). The map is seeded on one anchor; the others register once the keyframes explain
// their single-view estimates, or from a corners-only solve of the keyframes that see them
// beside registered ones (metric.register_from_marker_poses) where single views disagree, as
// IPPE-ambiguous views of small markers do: with the single-view path refused, the second
// path alone registers the whole board as well.
TEST(FullRun, ABoardOfUnsurveyedAnchorsRegistersBesideTheSeed) {
  const fs::path rec = Temp("board_rec");
  ASSERT_EQ(Monotag("synth --scenario marker_board --out " + rec.string() + " --force"), 0);
  const Trajectory truth = ReadTumTrajectory((rec / "gt" / "camera.tum").string());
  std::map<int, Eigen::Vector3d> true_centres;
  const nlohmann::json truth_markers = ReadJson(rec / "gt" / "markers.json");
  for (const auto& m : truth_markers["markers"]) {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (const auto& c : m["corners_world_m"]) centre += Eigen::Vector3d(c[0], c[1], c[2]) / 4.0;
    true_centres[m["id"].get<int>()] = centre;
  }
  struct Board {
    int frames = 0, with_marker = 0;
    double ate_m = 1.0, layout_rms_m = 1.0;
    std::map<int, Eigen::Vector3d> registered;  // centres
  };
  const auto run = [&](const std::string& name, const std::string& options) {
    const fs::path out = Temp(name);
    EXPECT_EQ(Monotag("run " + rec.string() + " --out " + out.string() + " --force " + options), 0);
    Board board;
    for (const auto& frame : ReadLines(out / "frames.jsonl"))
      for (const auto& m : frame["markers"])
        if (m["accepted"].get<bool>()) {
          ++board.with_marker;
          break;
        }
    const eval::EvalReport report = eval::Evaluate(eval::ReadEstimate(out.string()), truth, {});
    if (!report.maps.empty()) board.frames = report.maps[0].frames, board.ate_m = report.maps[0].ate_rmse_m;
    const nlohmann::json marker_map = ReadJson(out / "marker_map.json");
    for (const auto& m : marker_map["maps"][0]["markers"]) {
      if (m["state"] != "registered") continue;
      Eigen::Vector3d centre = Eigen::Vector3d::Zero();
      for (const auto& c : m["corners_world_m"]) centre += Eigen::Vector3d(c[0], c[1], c[2]) / 4.0;
      board.registered[m["id"].get<int>()] = centre;
    }
    // The layout without an alignment: every distance between two registered anchors.
    double sum = 0.0;
    int pairs = 0;
    for (const auto& [a, ca] : board.registered)
      for (const auto& [b, cb] : board.registered) {
        if (b <= a) continue;
        const double error = (ca - cb).norm() - (true_centres.at(a) - true_centres.at(b)).norm();
        sum += error * error;
        ++pairs;
      }
    if (pairs > 0) board.layout_rms_m = std::sqrt(sum / pairs);
    return board;
  };
  const Board board = run("board_out", "");
  const std::string single_views_refused = " --set metric.registration_max_disagreement_deg=0.05";
  const Board second = run("board_second", single_views_refused);
  const Board neither = run("board_neither", single_views_refused + " --set metric.register_from_marker_poses=false");
  std::printf("marker_board full: %d of %d frames with a marker, SE(3) ATE %.2f mm, %zu anchors registered, "
              "layout RMS %.3f mm; corners-only path alone: %zu anchors, %.2f mm, layout %.3f mm; neither: %zu\n",
              board.frames, board.with_marker, board.ate_m * 1000, board.registered.size(),
              board.layout_rms_m * 1000, second.registered.size(), second.ate_m * 1000,
              second.layout_rms_m * 1000, neither.registered.size());
  EXPECT_GE(board.frames, 0.98 * board.with_marker);
  EXPECT_LE(board.ate_m, 0.002);
  EXPECT_EQ(board.registered.size(), true_centres.size());
  EXPECT_LE(board.layout_rms_m, 0.001);
  EXPECT_EQ(second.registered.size(), true_centres.size());
  EXPECT_LE(second.ate_m, 0.002);
  EXPECT_LE(second.layout_rms_m, 0.001);
  EXPECT_LT(neither.registered.size(), true_centres.size() / 2);
}

// marker_sizes: anchor 3 (30 mm, seen from 0.3 to 1.9 m) is IPPE-ambiguous in every view it
// is accepted in, so no single view places it; its views together do (the corners-only
// solve at the keyframes' map poses, the other flip leaving a view above 1 px and 4 times the
// best). It registers where the markers alone say it is, relative to the other anchors.
TEST(FullRun, AnAnchorNoSingleViewResolvesRegistersFromItsViewsTogether) {
  const fs::path rec = Temp("sizes_rec");
  ASSERT_EQ(Monotag("synth --scenario marker_sizes --out " + rec.string() + " --force"), 0);
  std::map<int, Eigen::Vector3d> truth;
  const nlohmann::json true_markers = ReadJson(rec / "gt" / "markers.json");
  for (const auto& m : true_markers["markers"]) {
    truth[m["id"].get<int>()] = Eigen::Vector3d::Zero();
    for (const auto& c : m["corners_world_m"]) truth[m["id"].get<int>()] += Eigen::Vector3d(c[0], c[1], c[2]) / 4.0;
  }
  const auto registered = [&](const std::string& name, const std::string& options) {
    const fs::path out = Temp(name);
    EXPECT_EQ(Monotag("run " + rec.string() + " --out " + out.string() + " --force" + options), 0);
    int resolved_views = 0;
    for (const auto& frame : ReadLines(out / "frames.jsonl"))
      for (const auto& m : frame["markers"])
        resolved_views += m["id"] == 3 && m["accepted"].get<bool>() && m["ambiguity"] != "unresolved";
    EXPECT_EQ(resolved_views, 0) << "anchor 3 is meant to be ambiguous in every view";
    std::map<int, Eigen::Vector3d> centres;
    const nlohmann::json marker_map = ReadJson(out / "marker_map.json");  // kept: the loop walks into it
    for (const auto& m : marker_map["maps"][0]["markers"]) {
      if (m["state"] != "registered") continue;
      Eigen::Vector3d centre = Eigen::Vector3d::Zero();
      for (const auto& c : m["corners_world_m"]) centre += Eigen::Vector3d(c[0], c[1], c[2]) / 4.0;
      centres[m["id"].get<int>()] = centre;
    }
    return centres;
  };
  const auto with = registered("sizes_out", ""),
             without = registered("sizes_without", " --set metric.register_from_marker_poses=false");
  EXPECT_FALSE(without.count(3));
  ASSERT_TRUE(with.count(3));
  for (const auto& [id, centre] : with) {
    if (id == 3) continue;
    const double error = (with.at(3) - centre).norm() - (truth.at(3) - truth.at(id)).norm();
    std::printf("anchor 3 to anchor %d: %.3f mm off its true distance\n", id, error * 1000);
    EXPECT_LT(std::abs(error), 0.002) << "anchor " << id;
  }
}

// A second lap of the same loop is a revisit (tracker.keyframe_revisit_share): its frames are
// tracked in the first lap's keyframes, which lead the local map, and scheduled keyframes
// come at most once a second, so the map stops growing along a path it already holds; every
// frame keeps its pose and the accuracy stays.
TEST(FullRun, ASecondLapOfTheSameLoopAddsFewKeyFramesAndKeepsTheAccuracy) {
  const fs::path lap_scene = Temp("lap_scene.json"), scene_path = Temp("two_laps.json"), rec = Temp("two_laps_rec");
  ASSERT_EQ(std::system((std::string(MONOTAG_BINARY) + " synth --scenario desk_loop --print-scene > " +
                         lap_scene.string()).c_str()),
            0);
  nlohmann::json scene = ReadJson(lap_scene);
  const nlohmann::json lap = scene["camera_path"];  // a closed loop of 10 s
  const double period = lap.back()["t_s"].get<double>();
  for (size_t i = 1; i < lap.size(); ++i) {
    nlohmann::json waypoint = lap[i];
    waypoint["t_s"] = waypoint["t_s"].get<double>() + period;
    scene["camera_path"].push_back(waypoint);
  }
  scene["fps"] = 15.0;
  const int frames = static_cast<int>(std::lround(2 * period * 15.0));
  scene["frames"] = frames;
  WriteFileAtomically(scene_path.string(), scene.dump());
  ASSERT_EQ(Monotag("synth --scene " + scene_path.string() + " --out " + rec.string() + " --force"), 0);
  const Trajectory truth = ReadTumTrajectory((rec / "gt" / "camera.tum").string());
  struct Lap {
    int first = 0, second = 0;  // keyframes made in each lap
    double ate_m = 0.0;
    int frames = 0;
  };
  const auto run = [&](const std::string& name, const std::string& options) {
    const fs::path out = Temp(name);
    EXPECT_EQ(Monotag("run " + rec.string() + " --out " + out.string() + " --force " + options), 0);
    Lap result;
    for (const auto& e : ReadLines(out / "events.jsonl"))
      if (e["type"] == "keyframe") ++(e["frame"].get<int>() < frames / 2 ? result.first : result.second);
    const eval::EvalReport report = eval::Evaluate(eval::ReadEstimate(out.string()), truth, {});
    if (!report.maps.empty()) result.ate_m = report.maps[0].ate_rmse_m, result.frames = report.maps[0].frames;
    return result;
  };
  const Lap revisit = run("two_laps_out", "");
  const Lap every_lap = run("two_laps_every", "--set tracker.keyframe_revisit_share=1");
  std::printf("desk_loop twice: keyframes %d + %d (%d + %d without the revisit rule), SE(3) ATE %.2f mm (%.2f mm)\n",
              revisit.first, revisit.second, every_lap.first, every_lap.second, revisit.ate_m * 1000,
              every_lap.ate_m * 1000);
  EXPECT_EQ(revisit.frames, frames);
  EXPECT_EQ(every_lap.frames, frames);
  EXPECT_LE(revisit.second, 0.6 * revisit.first);
  EXPECT_GE(every_lap.second, 0.8 * every_lap.first);  // the rule, not the scene, makes the difference
  EXPECT_LE(revisit.ate_m, 0.0015);
  EXPECT_LE(revisit.ate_m, 1.1 * every_lap.ate_m);
}

// An unreadable frame in the middle of a recording, read by the front-end thread, stops the
// run with an I/O error (exit 3); the output folder is not created in its place.
TEST(FullRun, UnreadableFrameStopsTheRunWithAnIoError) {
  const fs::path rec = Temp("corrupt_rec"), out = Temp("corrupt_out");
  ASSERT_EQ(Monotag("synth --scenario desk_loop --frames 30 --out " + rec.string() + " --force"), 0);
  WriteFileAtomically((rec / "images" / "000012.png").string(), "not a png");
  fs::remove_all(out);
  for (const char* threads : {"1", "2"}) {
    EXPECT_EQ(Monotag("run " + rec.string() + " --threads " + threads + " --out " + out.string()), 3) << threads;
    EXPECT_FALSE(fs::exists(out)) << threads;
  }
}

// The config sections of the SLAM modes refuse unknown keys and bad values (exit 2) before
// anything is written, and an existing output is never replaced without --force (exit 3).
TEST(FullRun, BadConfigIsRefusedAndNothingIsOverwritten) {
  const fs::path rec = Temp("bad_rec");
  ASSERT_EQ(Monotag("synth --scenario desk_loop --frames 5 --out " + rec.string() + " --force"), 0);
  for (const std::string set : {"tracker.nonsense=1", "tracker.keyframe_interval=0", "tracker.keyframe_inlier_ratio=1.5",
                                "tracker.keyframe_min_inliers=-1", "tracker.weak_keyframe_interval=0",
                                "metric.nonsense=1", "metric.assist_weight=2", "metric.marker_sigma_px=0",
                                "metric.scale_min_keyframes=1", "metric.transition_map_after_s=0",
                                "tracker.anchor_merge_min_keyframes=0", "tracker.merge_max_anchor_disagreement_m=-1",
                                "tracker.marker_loop_min_correction_m=-0.1", "tracker.loop_min_consistency=-1",
                                "tracker.relocalization_places=-1", "tracker.fuse_points=maybe",
                                "metric.anchor_override_max_gap_s=-1",
                                "metric.closure_min_keyframes=1", "metric.closure_max_sigma=0",
                                "metric.closure_min_corner_sigma_px=-1", "metric.reanchor_min_depth_ratio=1.2",
                                "metric.reanchor_min_positive_depth=2", "metric.reanchor_rms_ceiling_px=0",
                                "marker_map.subset_veto_jump_m=0", "marker_map.subset_veto_min_unexplained=0",
                                "output.nonsense=true", "output.arbitrary_scale=7", "aruco.mode=turbo",
                                "aruco.fast_threshold_window=4", "recovery.search_consensus=5"}) {
    const fs::path out = Temp("bad_set_out");
    fs::remove_all(out);
    EXPECT_EQ(Monotag("run " + rec.string() + " --out " + out.string() + " --set " + set), 2) << set;
    EXPECT_FALSE(fs::exists(out)) << set;
  }
  const fs::path kept = Temp("kept");
  fs::remove_all(kept);
  fs::create_directories(kept);
  WriteFileAtomically((kept / "keep.txt").string(), "x");
  EXPECT_EQ(Monotag("run " + rec.string() + " --out " + kept.string()), 3);
  EXPECT_EQ(ReadTextFile((kept / "keep.txt").string()), "x");
  EXPECT_EQ(Monotag("run " + rec.string() + " --mode orb --out " + kept.string()), 3);
  EXPECT_TRUE(fs::exists(kept / "keep.txt"));
}

}  // namespace
}  // namespace monotag
