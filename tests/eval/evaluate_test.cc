#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "monotag/core/angles.h"
#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/json_geometry.h"
#include "monotag/eval/evaluate.h"
#include "monotag/eval/reference.h"

namespace monotag::eval {
namespace {

// 8 poses per revolution on a 1 m circle at 10 Hz: alternate offsets cancel in alignment.
Trajectory CircleReference(int n) {
  Trajectory reference;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * kPi * i / 8.0;
    reference.push_back({i * 100'000'000LL, Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ())),
                                                    Eigen::Vector3d(std::cos(a), std::sin(a), 0.0))});
  }
  return reference;
}

EstimatedPose Pose(int frame, const StampedPose& ref, const std::string& map, const Rigid3d& world_from_camera) {
  EstimatedPose pose;
  pose.frame = frame;
  pose.timestamp_ns = ref.timestamp_ns;
  pose.map_id = map;
  pose.world_from_camera = world_from_camera;
  return pose;
}

// An output folder holding `records` as its frames.jsonl.
std::string FramesFolder(const std::string& name, const std::vector<nlohmann::json>& records) {
  const std::string dir = (std::filesystem::temp_directory_path() / name).string();
  PrepareOutputDirectory(dir, true);
  std::string lines;
  for (const nlohmann::json& record : records) lines += record.dump() + "\n";
  WriteFileAtomically(dir + "/frames.jsonl", lines);
  return dir;
}

TEST(Evaluate, RigidlyTransformedEstimateHasZeroError) {
  const Trajectory reference = CircleReference(40);
  const Rigid3d est_from_ref(Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized())),
                             Eigen::Vector3d(3, -1, 2));
  Estimate estimate;
  estimate.total_frames = 40;
  for (int i = 0; i < 40; ++i) estimate.poses.push_back(Pose(i, reference[i], "map_0", est_from_ref * reference[i].world_from_body));
  const EvalReport report = Evaluate(estimate, reference, {});
  ASSERT_EQ(report.maps.size(), 1u);
  const MapReport& m = report.maps[0];
  EXPECT_EQ(m.align, "se3");
  EXPECT_LT(m.ate_rmse_m, 1e-9);
  EXPECT_LT(m.rot_rmse_deg, 1e-6);
  EXPECT_LT(m.rpe_1s_trans_mm, 1e-6);
  EXPECT_EQ(m.rpe_pairs, 30);  // pairs (i, i+10) for i = 0..29
  EXPECT_NEAR(m.sim3_scale, 1.0, 1e-9);
  EXPECT_DOUBLE_EQ(m.coverage, 1.0);
}

TEST(Evaluate, TwoMapsWithGapsHandComputed) {
  const Trajectory reference = CircleReference(64);
  Estimate estimate;
  estimate.total_frames = 64;
  // map_a: frames 0..31, exact but with alternating +-2 cm height errors -> ATE 0.02 exactly.
  for (int i = 0; i < 32; ++i) {
    Rigid3d pose = reference[i].world_from_body;
    pose.translation.z() += (i % 2 == 0 ? 0.02 : -0.02);
    estimate.poses.push_back(Pose(i, reference[i], "map_a", pose));
  }
  // frames 32..39 are missing; map_b: frames 40..55 as an arbitrary-scale copy (scale 3)
  // with frame 47 missing (an interruption for RPE).
  const Sim3d est_from_ref(3.0, Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX())), Eigen::Vector3d(1, 1, 1));
  for (int i = 40; i < 56; ++i) {
    if (i == 47) continue;
    EstimatedPose pose = Pose(i, reference[i], "map_b", est_from_ref.TransformPose(reference[i].world_from_body));
    pose.metric = false;
    estimate.poses.push_back(pose);
  }
  const EvalReport report = Evaluate(estimate, reference, {});
  ASSERT_EQ(report.maps.size(), 2u);
  EXPECT_EQ(report.total_frames, 64);
  EXPECT_EQ(report.valid_frames, 47);

  const MapReport& a = report.maps[0];  // primary: more frames
  EXPECT_EQ(a.map_id, "map_a");
  EXPECT_EQ(a.frames, 32);
  EXPECT_DOUBLE_EQ(a.coverage, 0.5);
  EXPECT_NEAR(a.ate_rmse_m, 0.02, 1e-9);
  EXPECT_NEAR(a.ate_median_m, 0.02, 1e-9);
  EXPECT_NEAR(a.ate_max_m, 0.02, 1e-9);
  // Over 1 s (10 frames, even offset) the relative height error is 0: both ends share the sign.
  EXPECT_EQ(a.rpe_pairs, 22);
  EXPECT_NEAR(a.rpe_1s_trans_mm, 0.0, 1e-6);

  const MapReport& b = report.maps[1];
  EXPECT_EQ(b.map_id, "map_b");
  EXPECT_EQ(b.align, "sim3");
  EXPECT_EQ(b.frames, 15);
  EXPECT_NEAR(b.sim3_scale, 1.0 / 3.0, 1e-9);
  EXPECT_LT(b.ate_rmse_m, 1e-9);
  // Intervals 40..46 (7 frames) and 48..55 (8 frames) are both shorter than 1 s + 1 frame.
  EXPECT_EQ(b.rpe_pairs, 0);
  const nlohmann::json json = ReportToJson(report);
  EXPECT_EQ(json["num_maps"], 2);
  EXPECT_EQ(json["primary"]["map_id"], "map_a");
  EXPECT_TRUE(json["primary"].contains("rpe_1s_rot_deg"));
}

TEST(Evaluate, ReadsFramesJsonlWithInvalidRecords) {
  const Trajectory reference = CircleReference(10);
  std::vector<nlohmann::json> records;
  for (int i = 0; i < 10; ++i) {
    nlohmann::json record = {{"schema", "monotag.frame/1"}, {"frame", i}, {"timestamp_s", i * 0.1}};
    if (i < 3) {
      record["camera"] = {{"valid", false}, {"world_from_camera", nullptr}};
    } else {
      record["camera"] = {{"valid", true}, {"map_id", "map_0"}, {"metric_state", "metric"},
                          {"world_from_camera", PoseToJson(reference[i].world_from_body)}};
    }
    records.push_back(record);
  }
  const std::string dir = FramesFolder("monotag_eval_out", records);
  const Estimate estimate = ReadEstimate(dir);
  EXPECT_EQ(estimate.total_frames, 10);
  ASSERT_EQ(estimate.poses.size(), 7u);
  EXPECT_EQ(estimate.poses[0].frame, 3);
  EvalOptions options;
  options.min_associated_poses = 7;
  const EvalReport report = Evaluate(estimate, reference, options);
  EXPECT_EQ(report.associated_poses, 7);
  EXPECT_NEAR(report.maps[0].coverage, 0.7, 1e-12);
  EXPECT_LT(report.maps[0].ate_rmse_m, 1e-9);

  std::string lines;
  for (const nlohmann::json& record : records) lines += record.dump() + "\n";
  WriteFileAtomically(dir + "/frames.jsonl", lines + "{not json\n");
  EXPECT_THROW(ReadEstimate(dir), IoError);
}

// A map's error split by how its poses came to be: live, made metric later, recovered
// offline. One revolution of alternating +-2 cm height errors leaves the alignment exact.
TEST(Evaluate, ErrorIsSplitByHowEachPoseCameToBe) {
  const Trajectory reference = CircleReference(32);
  std::vector<nlohmann::json> records;
  for (int i = 0; i < 32; ++i) {
    Rigid3d pose = reference[i].world_from_body;
    nlohmann::json camera = {{"valid", true}, {"map_id", "map_0"}, {"metric_state", "metric"},
                             {"metric_recovered_later", false}, {"recovered", nullptr}};
    if (i >= 16 && i < 24) {
      camera["metric_recovered_later"] = true;
      pose.translation.z() += (i % 2 == 0 ? 0.02 : -0.02);
    } else if (i >= 24) {
      camera["recovered"] = {{"method", "short-gap-pnp"}, {"inliers", 80}, {"rms_px", 0.9}, {"available_after_s", 1.0}};
    }
    camera["world_from_camera"] = PoseToJson(pose);
    records.push_back({{"frame", i}, {"timestamp_s", i * 0.1}, {"camera", camera}});
  }
  const EvalReport report = Evaluate(ReadEstimate(FramesFolder("monotag_eval_provenance", records)), reference, {});
  ASSERT_EQ(report.maps.size(), 1u);
  const MapReport& m = report.maps[0];
  EXPECT_NEAR(m.ate_rmse_m, 0.01, 1e-9);  // 8 of 32 frames 2 cm off
  ASSERT_EQ(m.by_provenance.size(), 3u);
  EXPECT_EQ(m.by_provenance[0].provenance, "live");
  EXPECT_EQ(m.by_provenance[0].frames, 16);
  EXPECT_LT(m.by_provenance[0].ate_rmse_m, 1e-9);
  EXPECT_EQ(m.by_provenance[1].provenance, "metric-later");
  EXPECT_EQ(m.by_provenance[1].frames, 8);
  EXPECT_NEAR(m.by_provenance[1].ate_rmse_m, 0.02, 1e-9);
  EXPECT_NEAR(m.by_provenance[1].ate_max_m, 0.02, 1e-9);
  EXPECT_EQ(m.by_provenance[2].provenance, "short-gap-pnp");
  EXPECT_EQ(m.by_provenance[2].frames, 8);
  EXPECT_LT(m.by_provenance[2].ate_rmse_m, 1e-9);
  const nlohmann::json json = ReportToJson(report);
  ASSERT_EQ(json["primary"]["by_provenance"].size(), 3u);
  EXPECT_EQ(json["primary"]["by_provenance"][1]["provenance"], "metric-later");
  EXPECT_NE(FormatReportTable(report).find("map_0 by provenance: live 16 frames"), std::string::npos);

  // A TUM estimate does not say how its poses came to be: no split, no line.
  Estimate tum;
  for (int i = 0; i < 32; ++i) tum.poses.push_back(Pose(i, reference[i], "map_0", reference[i].world_from_body));
  const EvalReport plain = Evaluate(tum, reference, {});
  EXPECT_TRUE(plain.maps[0].by_provenance.empty());
  EXPECT_EQ(FormatReportTable(plain).find("by provenance"), std::string::npos);
}

TEST(Evaluate, NothingAssociatedIsAnError) {
  const Trajectory reference = CircleReference(5);
  Estimate estimate;
  estimate.poses.push_back(Pose(0, {99'000'000'000LL, Rigid3d()}, "m", Rigid3d()));
  EXPECT_THROW(Evaluate(estimate, reference, {}), RunError);
}

std::string EvaluationError(const Estimate& estimate, const Trajectory& reference, const EvalOptions& options) {
  try {
    Evaluate(estimate, reference, options);
  } catch (const Error& error) {
    return error.what();
  }
  return "";
}

// One pose aligns onto its reference exactly: a score from it would read ATE 0.
TEST(Evaluate, TooFewAssociatedPosesMakeNoScore) {
  const Trajectory reference = CircleReference(20);
  Estimate estimate;
  estimate.poses.push_back(Pose(0, reference[3], "m", Rigid3d()));
  const std::string message = EvaluationError(estimate, reference, {});
  EXPECT_NE(message.find("only 1 of 1 estimated poses"), std::string::npos) << message;
  EXPECT_NE(message.find("at least 10"), std::string::npos) << message;
}

TEST(Evaluate, NanosecondsAgainstSecondsAreNamedAsAUnitMismatch) {
  const Trajectory reference = CircleReference(20);
  Estimate estimate;
  for (int i = 0; i < 20; ++i) {
    StampedPose in_wrong_unit = reference[i];
    in_wrong_unit.timestamp_ns *= 1'000'000'000LL;  // seconds written where nanoseconds belong
    estimate.poses.push_back(Pose(i, in_wrong_unit, "m", reference[i].world_from_body));
  }
  const std::string message = EvaluationError(estimate, reference, {});
  EXPECT_NE(message.find("only 1 of 20"), std::string::npos) << message;
  EXPECT_NE(message.find("factor of 1e+09"), std::string::npos) << message;
  EXPECT_NE(message.find("time units differ"), std::string::npos) << message;
}

TEST(Evaluate, NonPositiveToleranceOrRpeIntervalIsAConfigError) {
  const Trajectory reference = CircleReference(20);
  Estimate estimate;
  for (int i = 0; i < 20; ++i) estimate.poses.push_back(Pose(i, reference[i], "m", reference[i].world_from_body));
  EvalOptions options;
  options.rpe_delta_s = 0.0;
  EXPECT_THROW(Evaluate(estimate, reference, options), ConfigError);
  options = {};
  options.association_tolerance_s = -1.0;
  EXPECT_THROW(Evaluate(estimate, reference, options), ConfigError);
}

}  // namespace
}  // namespace monotag::eval

namespace monotag::eval {
namespace {

// Odometry-style reference: body poses at 10 Hz, a camera 5 cm ahead of the body and turned
// 90 deg, its clock 20 ms behind. Camera poses come from the interpolated body pose times
// the extrinsic; times outside the reference or across a gap get none.
TEST(Reference, BodyPosesBecomeCameraPosesBetweenSamples) {
  Trajectory body;
  for (int i = 0; i <= 10; ++i) {
    if (i == 6) continue;  // a 0.2 s gap
    const double t = 0.1 * i;
    body.push_back({SecondsToNs(t), Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * t, Eigen::Vector3d::UnitZ())),
                                            Eigen::Vector3d(t, 2.0 * t, 0.0))});
  }
  ReferenceModel model;
  model.camera_from_body = Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitX())),
                                   Eigen::Vector3d(0.0, 0.0, -0.05));
  model.time_offset_s = 0.02;
  model.max_gap_s = 0.15;
  const std::vector<TimestampNs> times = {SecondsToNs(0.13), SecondsToNs(0.28), SecondsToNs(0.55), SecondsToNs(0.99),
                                          SecondsToNs(-0.5)};
  const ReferenceAtTimes reference = ReferenceAt(body, times, model);
  ASSERT_EQ(reference.poses.size(), 2u);  // 0.57 falls in the gap, 1.01 and -0.48 outside
  EXPECT_EQ(reference.unreferenced, 3);
  for (const StampedPose& p : reference.poses) {
    const double t = NsToSeconds(p.timestamp_ns) + 0.02;
    const Rigid3d world_from_body(Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * t, Eigen::Vector3d::UnitZ())),
                                  Eigen::Vector3d(t, 2.0 * t, 0.0));
    const Rigid3d expected = world_from_body * model.camera_from_body.Inverse();
    EXPECT_LT((p.world_from_body.translation - expected.translation).norm(), 1e-9);
    EXPECT_LT(p.world_from_body.rotation.angularDistance(expected.rotation), 1e-9);
  }
  model.max_gap_s = -1.0;
  EXPECT_THROW(ReferenceAt(body, times, model), ConfigError);
}

}  // namespace
}  // namespace monotag::eval
