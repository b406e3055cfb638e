// `monotag bench`: a suite of a built-in scenario and the same recording scored against an
// odometry-style reference (body poses, an extrinsic, a clock offset); the baseline it
// writes passes, a baseline it cannot meet fails naming the entry and the metric.
#include <gtest/gtest.h>

#include "e2e_support.h"
#include "monotag/core/json_geometry.h"
#include "monotag/core/trajectory.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;
using e2e::Monotag;
using e2e::MonotagOutput;

fs::path Temp(const std::string& name) { return e2e::TempPath("monotag_bench_", name); }

TEST(Bench, ASuiteScoresItsEntriesAndHoldsThemToTheBaseline) {
  const fs::path dir = Temp("suite");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path rec = dir / "desk";
  ASSERT_EQ(Monotag("synth --scenario desk_loop --frames 60 --out " + rec.string() + " --force"), 0);
  // The same camera path as a body's odometry: body = camera · camera_from_body, its clock
  // 25 ms ahead of the images'.
  const Rigid3d camera_from_body(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY())),
                                 Eigen::Vector3d(0.02, -0.05, 0.1));
  Trajectory body;
  for (const StampedPose& p : ReadTumTrajectory((rec / "gt" / "camera.tum").string()))
    body.push_back({p.timestamp_ns + SecondsToNs(0.025), p.world_from_body * camera_from_body});
  WriteTumTrajectory((dir / "odometry.tum").string(), body);
  nlohmann::json suite = {
      {"schema", "monotag.bench_suite/1"},
      {"baseline", "baseline.json"},
      {"entries",
       {{{"name", "scenario"}, {"scenario", "desk_loop"}, {"frames", 60}, {"mode", "full"},
         {"tolerances", {{"se3_ate_mm", 0.05}, {"primary_coverage", 0.0}}}},
        {{"name", "odometry"}, {"recording", "desk"}, {"mode", "full"},
         {"reference", {{"path", "odometry.tum"}, {"camera_from_body", PoseToJson(camera_from_body)},
                        {"time_offset_s", 0.025}}},
         {"tolerances", {{"se3_ate_mm", 0.05}}}}}}};
  WriteFileAtomically((dir / "suite.json").string(), suite.dump(2));
  const std::string bench = "bench " + (dir / "suite.json").string() + " --out " + (dir / "out").string() + " --jobs 2";
  // --check reads the suite and the settings, lists the entries, and renders nothing.
  const std::string check = "bench " + (dir / "suite.json").string() + " --check";
  std::string checked;
  EXPECT_EQ(MonotagOutput(check, &checked), 0) << checked;
  EXPECT_NE(checked.find("scenario: scenario desk_loop seed 1, mode full, not in the baseline"), std::string::npos)
      << checked;
  EXPECT_NE(checked.find("2 entries, its baseline not written yet"), std::string::npos) << checked;
  EXPECT_FALSE(fs::exists(dir / "out"));
  ASSERT_EQ(Monotag(bench + " --update-baseline"), 0);
  EXPECT_EQ(MonotagOutput(check, &checked), 0) << checked;
  EXPECT_NE(checked.find("2 entries, every one in the baseline"), std::string::npos) << checked;
  const nlohmann::json baseline = e2e::ReadJson(dir / "baseline.json")["entries"];
  const double ate = baseline["scenario"]["se3_ate_mm"].get<double>();
  EXPECT_GT(ate, 0.0);
  EXPECT_LT(ate, 2.0);
  // The odometry reference through its extrinsic and offset is the camera's ground truth.
  EXPECT_NEAR(baseline["odometry"]["se3_ate_mm"].get<double>(), ate, 1e-6);
  EXPECT_DOUBLE_EQ(baseline["odometry"]["primary_coverage"].get<double>(), 1.0);
  // Each run's peak memory, from its summary.json: a process of this size holds tens of MiB.
  const double rss = baseline["scenario"]["peak_rss_mb"].get<double>();
  EXPECT_GT(rss, 20.0);
  EXPECT_LT(rss, 2048.0);
  EXPECT_DOUBLE_EQ(rss, e2e::ReadJson(dir / "out" / "runs" / "scenario" / "summary.json")["peak_rss_mb"].get<double>());

  std::string printed;
  EXPECT_EQ(MonotagOutput(bench, &printed), 3) << printed;  // a report is there: --force
  EXPECT_EQ(MonotagOutput(bench + " --force", &printed), 0) << printed;
  const nlohmann::json report = e2e::ReadJson(dir / "out" / "report.json");
  ASSERT_EQ(report["entries"].size(), 2u);
  EXPECT_TRUE(report["regressions"].empty());
  EXPECT_NE(ReadTextFile((dir / "out" / "report.md").string()).find("| scenario | full |"), std::string::npos);

  // A deliberately worse configuration (a tenth of the ORB features) regresses, named.
  EXPECT_EQ(MonotagOutput(bench + " --force --set tracker.orb_features=150", &printed), 1);
  EXPECT_NE(printed.find("entry scenario: se3_ate_mm"), std::string::npos) << printed;

  nlohmann::json stricter = e2e::ReadJson(dir / "baseline.json");
  stricter["entries"]["odometry"]["se3_ate_mm"] = ate / 10;
  WriteFileAtomically((dir / "baseline.json").string(), stricter.dump(2));
  EXPECT_EQ(MonotagOutput(bench + " --force", &printed), 1);
  EXPECT_NE(printed.find("entry odometry: se3_ate_mm"), std::string::npos) << printed;
  EXPECT_EQ(printed.find("entry scenario:"), std::string::npos) << printed;

  suite["entries"][1]["recording"] = "missing";
  WriteFileAtomically((dir / "suite.json").string(), suite.dump(2));
  EXPECT_EQ(MonotagOutput(bench + " --force", &printed), 1);
  EXPECT_NE(printed.find("entry odometry: failed to run"), std::string::npos) << printed;
  suite["entries"][1]["tolerances"] = {{"ate", 1.0}};
  WriteFileAtomically((dir / "suite.json").string(), suite.dump(2));
  EXPECT_EQ(MonotagOutput(bench + " --force", &printed), 2);
  EXPECT_NE(printed.find("unknown metric 'ate'"), std::string::npos) << printed;
}

// The suites the project keeps: each reads, every entry's settings are valid, and its
// baseline holds every entry (an entry without one would be run and never compared).
TEST(Bench, TheProjectsSuitesAreValidAndTheirBaselinesHoldEveryEntry) {
  int suites = 0;
  for (const auto& file : fs::directory_iterator(fs::path(MONOTAG_SOURCE_DIR) / "benchmarks" / "suites")) {
    const std::string name = file.path().filename().string();
    if (file.path().extension() != ".json" || name.find(".baseline.") != std::string::npos) continue;
    std::string printed;
    EXPECT_EQ(MonotagOutput("bench " + file.path().string() + " --check", &printed), 0) << name << ": " << printed;
    EXPECT_NE(printed.find("every one in the baseline"), std::string::npos) << name << ": " << printed;
    ++suites;
  }
  EXPECT_GE(suites, 2);
}

// Odin-style: a scenario rendered with a device's odometry at 200 Hz (a body fixed to the
// camera, its clock 7 ms ahead, `synth --odometry-hz`), scored through the known extrinsic
// and offset with the reference interpolated at the images' times, gives the score of the
// camera's own ground truth.
TEST(Bench, DeviceOdometryAt200HzReproducesTheGroundTruthScore) {
  const fs::path dir = Temp("odin");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const nlohmann::json extrinsic = {{"t_m", {0.0, -0.02, -0.04}}, {"q_wxyz", {0.5, 0.5, -0.5, 0.5}}};
  const nlohmann::json suite = {
      {"schema", "monotag.bench_suite/1"},
      {"entries",
       {{{"name", "truth"}, {"scenario", "desk_loop"}, {"frames", 60}, {"mode", "full"}},
        {{"name", "odin"}, {"scenario", "desk_loop"}, {"frames", 60}, {"mode", "full"}, {"odometry_hz", 200},
         {"reference", {{"path", "gt/odometry.tum"}, {"camera_from_body", extrinsic}, {"time_offset_s", 0.007}}}}}}};
  WriteFileAtomically((dir / "suite.json").string(), suite.dump(2));
  ASSERT_EQ(Monotag("bench " + (dir / "suite.json").string() + " --out " + (dir / "out").string() + " --jobs 2"), 0);
  std::map<std::string, nlohmann::json> entries;
  const nlohmann::json report = e2e::ReadJson(dir / "out" / "report.json");
  for (const auto& e : report["entries"]) entries[e["name"].get<std::string>()] = e;
  ASSERT_EQ(entries.size(), 2u);
  const nlohmann::json described = e2e::ReadJson(dir / "out" / "recordings" / "desk_loop_seed1_frames60_odometry200" /
                                                 "gt" / "odometry.json");
  EXPECT_DOUBLE_EQ(described["time_offset_s"].get<double>(), 0.007);
  EXPECT_EQ(described["camera_from_body"]["t_m"], extrinsic["t_m"]);
  const double truth = entries["truth"]["metrics"]["se3_ate_mm"].get<double>();
  EXPECT_GT(truth, 0.0);
  EXPECT_NEAR(entries["odin"]["metrics"]["se3_ate_mm"].get<double>(), truth, 0.02);
  EXPECT_DOUBLE_EQ(entries["odin"]["metrics"]["primary_coverage"].get<double>(), 1.0);
  EXPECT_EQ(entries["odin"]["frames_without_reference"], 0);
}

}  // namespace
}  // namespace monotag
