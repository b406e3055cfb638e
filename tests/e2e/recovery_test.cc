// Retrospective recovery end to end: frames before the first localisation are localised in
// the final map (recovered.method prefix-pnp) with the accuracy of the forward frames, every
// other record stays byte-identical to a run without recovery, and black frames stay
// without a pose.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "e2e_support.h"
#include "monotag/core/alignment.h"
#include "monotag/core/json_geometry.h"
#include "monotag/core/trajectory.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;
using e2e::Monotag;
using e2e::ReadJsonLines;

fs::path Temp(const std::string& name) { return e2e::TempPath("monotag_recovery_", name); }

fs::path DeskLoop(const std::string& name, int frames) {
  const fs::path rec = Temp(name);
  e2e::MakeSharedFixture(rec / "recording.json", [&] {
    EXPECT_EQ(Monotag("synth --scenario desk_loop --frames " + std::to_string(frames) + " --out " + rec.string() +
                      " --force"),
              0);
  });
  return rec;
}

// room_walk's first 260 frames (848x480), rendered once for the tests that share it.
fs::path RoomWalkStart() {
  const fs::path rec = Temp("room_walk");
  e2e::MakeSharedFixture(rec / "recording.json", [&] {
    EXPECT_EQ(Monotag("synth --scenario room_walk --frames 260 --out " + rec.string() + " --force"), 0);
  });
  return rec;
}

std::vector<std::string> Lines(const fs::path& path) {
  std::vector<std::string> lines;
  ForEachDataLine(path.string(), [&](const std::string& line, int) { lines.push_back(line); });
  return lines;
}

// The same run with the recovery pass and without it: both must succeed.
bool RunWithAndWithoutRecovery(const fs::path& rec, const std::string& options, const fs::path& with,
                               const fs::path& without) {
  return Monotag("run " + rec.string() + options + " --out " + with.string() + " --force") == 0 &&
         Monotag("run " + rec.string() + options + " --set recovery.enabled=false --out " + without.string() +
                 " --force") == 0;
}

// Mode orb: the two-view start leaves the frames after its reference frame without a pose
// (frames 1-4 of desk_loop); the final map sees them. Their error, through the Sim(3) alignment of the forward frames alone (not refitted
// with them), is that of the forward frames.
TEST(Recovery, FramesBeforeTheTwoViewStartAreLocalisedInTheFinalMap) {
  const fs::path rec = DeskLoop("rec", 60);
  const fs::path with = Temp("with"), without = Temp("without");
  ASSERT_TRUE(RunWithAndWithoutRecovery(rec, " --mode orb", with, without));
  const std::vector<nlohmann::json> records = ReadJsonLines(with / "frames.jsonl");
  const std::vector<std::string> with_lines = Lines(with / "frames.jsonl"), without_lines = Lines(without / "frames.jsonl");
  ASSERT_EQ(with_lines.size(), without_lines.size());

  const Trajectory truth = ReadTumTrajectory((rec / "gt" / "camera.tum").string());
  std::vector<Eigen::Vector3d> forward_est, forward_ref;
  std::vector<size_t> recovered, invalid_without;
  for (size_t i = 0; i < records.size(); ++i)
    if (!nlohmann::json::parse(without_lines[i])["camera"]["valid"].get<bool>()) invalid_without.push_back(i);
  for (size_t i = 0; i < records.size(); ++i) {
    const nlohmann::json& camera = records[i]["camera"];
    if (!camera["recovered"].is_null()) {
      EXPECT_EQ(camera["recovered"]["method"], "prefix-pnp");
      EXPECT_GE(camera["recovered"]["inliers"].get<int>(), 30);
      EXPECT_LE(camera["recovered"]["rms_px"].get<double>(), 3.0);
      EXPECT_TRUE(camera["valid"].get<bool>());
      recovered.push_back(i);
      continue;
    }
    // Every record the recovery did not touch is the same bytes as without it.
    EXPECT_EQ(with_lines[i], without_lines[i]) << "frame " << i;
    if (camera["valid"].get<bool>()) {
      forward_est.push_back(PoseFromJson(camera["world_from_camera"], "est").translation);
      forward_ref.push_back(truth[i].world_from_body.translation);
    }
  }
  // The frames of the two-view start (its reference frame is posed by it) are all recovered.
  ASSERT_FALSE(invalid_without.empty()) << "nothing to recover";
  EXPECT_EQ(recovered, invalid_without);
  const auto ref_from_est = AlignUmeyama(forward_est, forward_ref, /*estimate_scale=*/true);
  ASSERT_TRUE(ref_from_est.has_value());
  double worst_forward = 0.0, worst_recovered = 0.0;
  for (size_t k = 0; k < forward_est.size(); ++k)
    worst_forward = std::max(worst_forward, ((*ref_from_est) * forward_est[k] - forward_ref[k]).norm());
  for (const size_t i : recovered) {
    const Eigen::Vector3d est = PoseFromJson(records[i]["camera"]["world_from_camera"], "est").translation;
    worst_recovered = std::max(worst_recovered, ((*ref_from_est) * est - truth[i].world_from_body.translation).norm());
  }
  EXPECT_LT(worst_recovered, 0.01) << "forward frames at most " << worst_forward << " m";
  int events = 0;
  for (const nlohmann::json& e : ReadJsonLines(with / "events.jsonl"))
    events += e["type"] == "recovery" && e["detail"].get<std::string>().rfind("prefix-pnp", 0) == 0;
  EXPECT_EQ(events, 1);
  EXPECT_EQ(e2e::ReadJson(with / "summary.json")["recovered_frames"]["prefix-pnp"], recovered.size());
}

// late_markers (markers under blank cards for the first 4 s), rendered at 15 Hz: the map
// explores at arbitrary scale, becomes metric once the markers appear, and the first 4 s
// are published metric afterwards (metric_recovered_later, or prefix-pnp for the frames of
// the two-view start), within 1 cm of the truth through the SE(3) alignment of the frames
// posed metric as they came.
TEST(Recovery, TheFirstSecondsBeforeTheMarkersAppearArePublishedMetric) {
  const fs::path rec = Temp("late"), with = Temp("late_with"), without = Temp("late_without");
  if (!fs::exists(rec / "recording.json")) {
    ASSERT_EQ(Monotag("synth --scenario late_markers --fps 15 --out " + rec.string() + " --force"), 0);
  }
  const std::string early_new_map = " --set tracker.max_lost_frames=5";
  ASSERT_TRUE(RunWithAndWithoutRecovery(rec, early_new_map, with, without));
  const std::vector<std::string> with_lines = Lines(with / "frames.jsonl"), without_lines = Lines(without / "frames.jsonl");
  ASSERT_EQ(with_lines.size(), 150u);
  const Trajectory truth = ReadTumTrajectory((rec / "gt" / "camera.tum").string());
  std::vector<Eigen::Vector3d> live_est, live_ref;
  std::vector<std::pair<size_t, Eigen::Vector3d>> early;
  int early_frames = 0, marker_frames = 0, posed_marker_frames = 0, posed_frames = 0;
  for (size_t i = 0; i < with_lines.size(); ++i) {
    const nlohmann::json record = nlohmann::json::parse(with_lines[i]);
    const nlohmann::json& camera = record["camera"];
    const bool admitted = std::any_of(record["markers"].begin(), record["markers"].end(),
                                      [](const nlohmann::json& m) { return m["accepted"] && m["role"] == "anchor"; });
    marker_frames += admitted;
    posed_frames += camera["valid"].get<bool>();
    posed_marker_frames += admitted && camera["valid"].get<bool>();
    if (camera["recovered"].is_null()) {
      EXPECT_EQ(with_lines[i], without_lines[i]) << "frame " << i;
    }
    const bool later = camera["metric_recovered_later"].get<bool>() || !camera["recovered"].is_null();
    if (record["timestamp_s"].get<double>() < 4.0) {
      ++early_frames;
      if (camera["valid"].get<bool>() && later)
        early.push_back({i, PoseFromJson(camera["world_from_camera"], "est").translation});
    } else if (camera["valid"].get<bool>() && !later) {
      live_est.push_back(PoseFromJson(camera["world_from_camera"], "est").translation);
      live_ref.push_back(truth[i].world_from_body.translation);
    }
  }
  EXPECT_GE(early.size(), static_cast<size_t>(0.9 * early_frames));
  // The marker-frame coverage is the share of the marker frames posed, whatever ORB adds.
  const nlohmann::json summary = e2e::ReadJson(with / "summary.json");
  ASSERT_GT(posed_frames, marker_frames);
  EXPECT_EQ(summary["frames_with_admitted_marker"].get<int>(), marker_frames);
  EXPECT_DOUBLE_EQ(summary["coverage_of_marker_frames"].get<double>(),
                   static_cast<double>(posed_marker_frames) / marker_frames);
  ASSERT_GE(live_est.size(), 10u);
  const auto ref_from_est = AlignUmeyama(live_est, live_ref, /*estimate_scale=*/false);
  ASSERT_TRUE(ref_from_est.has_value());
  double worst = 0.0;
  for (const auto& [i, est] : early) worst = std::max(worst, ((*ref_from_est) * est - truth[i].world_from_body.translation).norm());
  EXPECT_LT(worst, 0.01);
}

// A black stretch inside tracked motion: the black frames stay without a pose with recovery.
TEST(Recovery, BlackFramesInAShortGapStayWithoutAPose) {
  const fs::path rec = Temp("blank");
  fs::remove_all(rec);
  fs::copy(DeskLoop("rec", 60), rec, fs::copy_options::recursive);
  e2e::BlackenFrames(rec, 30, 35);
  for (const std::string mode : {"orb", "full"}) {
    const fs::path out = Temp("blank_out_" + mode);
    ASSERT_EQ(Monotag("run " + rec.string() + " --mode " + mode + " --out " + out.string() + " --force"), 0);
    for (const nlohmann::json& record : ReadJsonLines(out / "frames.jsonl")) {
      const int frame = record["frame"].get<int>();
      if (frame >= 30 && frame < 35) {
        EXPECT_FALSE(record["camera"]["valid"].get<bool>()) << mode << " frame " << frame;
      } else if (frame >= 35) {
        EXPECT_TRUE(record["camera"]["valid"].get<bool>()) << mode << " frame " << frame;
      }
    }
  }
}

// The short-gap pass: a tracker that gives up after two lost frames and never resumes in
// another map (so the black stretch ends tracking and a new map starts from two views, and
// merges back later) leaves the frames between the black stretch and the new map's second
// view without a forward pose, though they see the final map. They are recovered
// (short-gap-pnp) within 1 cm of the truth through the Sim(3) alignment of the frames posed
// as they came; the black frames stay invalid.
TEST(Recovery, FramesBesideABlackStretchThatForwardTrackingMissedAreRecovered) {
  const fs::path rec = Temp("gap");
  fs::remove_all(rec);
  fs::copy(DeskLoop("rec150", 150), rec, fs::copy_options::recursive);
  e2e::BlackenFrames(rec, 60, 65);
  const fs::path out = Temp("gap_out");
  ASSERT_EQ(Monotag("run " + rec.string() + " --mode orb --set tracker.max_lost_frames=2"
                    " --set tracker.relocalization_other_map_places=0 --out " + out.string() + " --force"),
            0);
  const Trajectory truth = ReadTumTrajectory((rec / "gt" / "camera.tum").string());
  std::vector<Eigen::Vector3d> est, ref;
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> recovered;  // estimate, truth
  for (const nlohmann::json& record : ReadJsonLines(out / "frames.jsonl")) {
    const int frame = record["frame"].get<int>();
    const nlohmann::json& camera = record["camera"];
    if (frame >= 60 && frame < 65) {
      EXPECT_FALSE(camera["valid"].get<bool>()) << "black frame " << frame;
      continue;
    }
    if (!camera["valid"].get<bool>()) continue;
    const Eigen::Vector3d p = PoseFromJson(camera["world_from_camera"], "est").translation;
    if (!camera["recovered"].is_null() && camera["recovered"]["method"] == "short-gap-pnp") {
      EXPECT_GT(frame, 64) << "only frames beside the black stretch";
      EXPECT_LT(frame, 75);
      recovered.push_back({p, truth[frame].world_from_body.translation});
    } else if (camera["recovered"].is_null()) {
      est.push_back(p);
      ref.push_back(truth[frame].world_from_body.translation);
    }
  }
  ASSERT_FALSE(recovered.empty()) << "forward tracking missed no frame beside the black stretch";
  const auto ref_from_est = AlignUmeyama(est, ref, /*estimate_scale=*/true);
  ASSERT_TRUE(ref_from_est.has_value());
  for (const auto& [e, r] : recovered) EXPECT_LT(((*ref_from_est) * e - r).norm(), 0.01);
  const nlohmann::json summary = e2e::ReadJson(out / "summary.json");
  EXPECT_EQ(summary["recovered_frames"]["short-gap-pnp"].get<size_t>(), recovered.size());
}

// room_walk's first 260 frames (848x480): a turn at 190 deg/s towards a bare wall loses
// tracking, a new map started there (after 5 lost frames; by default the tracker waits
// longer and relocalises in the metric map before) never becomes metric and is lost again
// when the camera turns back, where the metric map resumes. The arbitrary-scale island does not
// split the gap: with recovery its frames and those around it are posed in the metric map
// (short-gap-pnp), no other record changes, and every recovered pose is as near the truth
// (SE(3) alignment of the frames posed as they came) as the map structure it rests on
// allows: the wall's points come from forward frames that miss by up to 4 cm, and the cut's
// last forward frames by up to 9 cm; recovered ones miss by less than the worst forward
// frame, 2.5 cm RMS against 2.2 cm forward (under 3 cm).
TEST(Recovery, AnArbitraryScaleIslandInAGapIsPosedInTheMetricMap) {
  const fs::path rec = RoomWalkStart();
  const fs::path with = Temp("room_walk_with"), without = Temp("room_walk_without");
  const std::string early_new_map = " --set tracker.max_lost_frames=5";
  ASSERT_TRUE(RunWithAndWithoutRecovery(rec, early_new_map, with, without));
  const std::vector<std::string> with_lines = Lines(with / "frames.jsonl"), without_lines = Lines(without / "frames.jsonl");
  ASSERT_EQ(with_lines.size(), without_lines.size());
  const Trajectory truth = ReadTumTrajectory((rec / "gt" / "camera.tum").string());
  std::vector<Eigen::Vector3d> forward_est, forward_ref;
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> recovered;  // estimate, truth
  int island = 0;
  for (size_t i = 0; i < with_lines.size(); ++i) {
    const nlohmann::json camera = nlohmann::json::parse(with_lines[i])["camera"];
    const nlohmann::json before = nlohmann::json::parse(without_lines[i])["camera"];
    if (camera["recovered"].is_null() || camera["recovered"]["method"] != "short-gap-pnp") {
      EXPECT_EQ(with_lines[i], without_lines[i]) << "frame " << i;
      if (camera["valid"].get<bool>() && camera["recovered"].is_null()) {
        forward_est.push_back(PoseFromJson(camera["world_from_camera"], "est").translation);
        forward_ref.push_back(truth[i].world_from_body.translation);
      }
      continue;
    }
    EXPECT_FALSE(before["valid"].get<bool>()) << "frame " << i;
    EXPECT_EQ(camera["metric_state"], "metric");
    island += before["reason"] == "map_not_metric" && before["map_id"] != camera["map_id"];
    recovered.push_back({PoseFromJson(camera["world_from_camera"], "est").translation, truth[i].world_from_body.translation});
  }
  EXPECT_GE(island, 2) << "frames of the arbitrary-scale island posed in the metric map";
  ASSERT_GE(recovered.size(), 15u);
  const auto ref_from_est = AlignUmeyama(forward_est, forward_ref, /*estimate_scale=*/false);
  ASSERT_TRUE(ref_from_est.has_value());
  double worst_forward = 0.0;
  for (size_t i = 0; i < forward_est.size(); ++i)
    worst_forward = std::max(worst_forward, ((*ref_from_est) * forward_est[i] - forward_ref[i]).norm());
  double worst = 0.0, sum_squared = 0.0;
  for (const auto& [e, r] : recovered) {
    const double error = ((*ref_from_est) * e - r).norm();
    worst = std::max(worst, error);
    sum_squared += error * error;
  }
  EXPECT_LT(worst, worst_forward);
  EXPECT_LT(std::sqrt(sum_squared / static_cast<double>(recovered.size())), 0.03);
}

// The glance east of room_walk's start (190 deg/s, then a slow turn along a wall the first
// keyframes do not see): tracking is lost at frame 98 and the short-gap pass recovers the
// frames after it. Every frame between two recovered ones is recovered too: a frame the
// keyframes near the gap's ends do not match is matched against the keyframe a neighbour
// was recovered on, with a consensus its tracking then confirms (frames 114-116 stayed a
// hole when only the gap's ends were searched with the forward relocalisation's consensus
// of 30). At the gap's start, the turn at 110-190 deg/s leaves at most four frames without
// a pose: the frame beside the first recovered one is tracked from it with the motion
// between that frame and the next (frame 102 stayed unposed without that motion). Each
// recovered pose misses by less than the worst forward frame.
TEST(Recovery, NoHoleIsLeftBetweenTwoRecoveredFrames) {
  const fs::path rec = RoomWalkStart();
  const fs::path out = Temp("room_walk_no_hole");
  ASSERT_EQ(Monotag("run " + rec.string() + " --out " + out.string() + " --force"), 0);
  const std::vector<nlohmann::json> records = ReadJsonLines(out / "frames.jsonl");
  const Trajectory truth = ReadTumTrajectory((rec / "gt" / "camera.tum").string());
  std::vector<char> kind;  // F forward, R recovered in a short gap, . no pose
  std::vector<Eigen::Vector3d> forward_est, forward_ref;
  for (size_t i = 0; i < records.size(); ++i) {
    const nlohmann::json& camera = records[i]["camera"];
    const bool gap = !camera["recovered"].is_null() && camera["recovered"]["method"] == "short-gap-pnp";
    kind.push_back(!camera["valid"].get<bool>() ? '.' : gap ? 'R' : 'F');
    if (kind.back() == 'F' && camera["recovered"].is_null()) {
      forward_est.push_back(PoseFromJson(camera["world_from_camera"], "est").translation);
      forward_ref.push_back(truth[i].world_from_body.translation);
    }
  }
  ASSERT_GE(std::count(kind.begin(), kind.end(), 'R'), 25) << "the glance's gap is recovered";
  const auto lost = std::find(kind.begin(), kind.end(), '.');
  EXPECT_LE(std::find(lost, kind.end(), 'R') - lost, 4) << "unposed frames at the glance's start";
  for (size_t i = 0; i < kind.size(); ++i) {
    if (kind[i] != '.') continue;
    const auto before = std::find_if(kind.rbegin() + static_cast<long>(kind.size() - i), kind.rend(),
                                     [](char k) { return k != '.'; });
    const auto after = std::find_if(kind.begin() + static_cast<long>(i), kind.end(), [](char k) { return k != '.'; });
    EXPECT_FALSE(before != kind.rend() && *before == 'R' && after != kind.end() && *after == 'R')
        << "frame " << i << " without a pose between two recovered frames";
  }
  const auto ref_from_est = AlignUmeyama(forward_est, forward_ref, /*estimate_scale=*/false);
  ASSERT_TRUE(ref_from_est.has_value());
  double worst_forward = 0.0;
  for (size_t i = 0; i < forward_est.size(); ++i)
    worst_forward = std::max(worst_forward, ((*ref_from_est) * forward_est[i] - forward_ref[i]).norm());
  for (size_t i = 0; i < records.size(); ++i) {
    if (kind[i] != 'R') continue;
    const Eigen::Vector3d estimate = PoseFromJson(records[i]["camera"]["world_from_camera"], "est").translation;
    EXPECT_LT(((*ref_from_est) * estimate - truth[i].world_from_body.translation).norm(), worst_forward) << "frame " << i;
  }
}

}  // namespace
}  // namespace monotag
