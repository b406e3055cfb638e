// The command line's self-description: the version and revision, every configuration key
// listed with its default, unit, range and meaning, bad values refused with the key, the
// value and the allowed range, and an effective configuration that reads back as a profile.
#include <gtest/gtest.h>

#include <set>

#include "e2e_support.h"
#include "monotag/core/trajectory.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;
using e2e::Monotag;
using e2e::MonotagOutput;
using e2e::ReadJson;

fs::path Temp(const std::string& name) { return e2e::TempPath("monotag_cli_", name); }

// A short recording of its own for each test (ctest runs them side by side).
fs::path Recording() {
  const fs::path path = Temp(std::string("rec_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  EXPECT_EQ(Monotag("synth --scenario desk_loop --frames 12 --out " + path.string() + " --force"), 0);
  return path;
}

TEST(Cli, VersionNamesTheRevisionAndTheOutputsCarryIt) {
  std::string printed;
  ASSERT_EQ(MonotagOutput("--version", &printed), 0);
  EXPECT_EQ(printed.rfind("monotag 0.1.0 (", 0), 0u) << printed;
  const fs::path out = Temp("version_out");
  ASSERT_EQ(Monotag("run " + Recording().string() + " --mode markers --out " + out.string() + " --force"), 0);
  const nlohmann::json built_by = ReadJson(out / "summary.json")["built_by"];
  EXPECT_EQ(built_by["version"], "0.1.0");
  EXPECT_FALSE(built_by["revision"].get<std::string>().empty());
  EXPECT_NE(printed.find(built_by["revision"].get<std::string>()), std::string::npos);
  EXPECT_EQ(ReadJson(out / "effective_config.json")["built_by"], built_by);
}

TEST(Cli, ConfigListDescribesEveryKeyARunUses) {
  std::string printed;
  ASSERT_EQ(MonotagOutput("config --list --json", &printed), 0);
  std::set<std::string> listed;
  for (const nlohmann::json& row : nlohmann::json::parse(printed)) {
    listed.insert(row["key"].get<std::string>());
    EXPECT_FALSE(row["meaning"].get<std::string>().empty()) << row["key"];
    EXPECT_TRUE(row.contains("default") && row.contains("unit") && row.contains("range")) << row["key"];
  }
  const fs::path out = Temp("list_out");
  ASSERT_EQ(Monotag("run " + Recording().string() + " --mode markers --out " + out.string() + " --force"), 0);
  int checked = 0;
  const nlohmann::json effective = ReadJson(out / "effective_config.json");
  for (const auto& entry : effective.items()) {
    const std::string key = entry.key();
    const nlohmann::json& value = entry.value();
    if (key == "schema" || key == "built_by") continue;
    if (!value.is_object()) {
      EXPECT_TRUE(listed.count(key)) << key;
      ++checked;
      continue;
    }
    for (const auto& item : value.items()) {
      EXPECT_TRUE(listed.count(key + "." + item.key())) << key << "." << item.key() << " is not listed";
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
  std::string table;
  ASSERT_EQ(MonotagOutput("config --list", &table), 0);
  EXPECT_NE(table.find("tracker.keyframe_inlier_ratio"), std::string::npos);
}

TEST(Cli, ABadValueNamesTheKeyTheValueAndTheRange) {
  const fs::path out = Temp("bad_out");
  fs::remove_all(out);
  const fs::path rec = Recording();
  std::string printed;
  EXPECT_EQ(MonotagOutput("run " + rec.string() + " --out " + out.string() + " --set tracker.keyframe_inlier_ratio=1.5",
                          &printed),
            2);
  EXPECT_NE(printed.find("tracker.keyframe_inlier_ratio must be in (0, 1], got 1.5"), std::string::npos) << printed;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(MonotagOutput("run " + rec.string() + " --out " + out.string() + " --set admission.min_contrast=300",
                          &printed),
            2);
  EXPECT_NE(printed.find("admission.min_contrast must be in [0, 255], got 300"), std::string::npos) << printed;
  EXPECT_FALSE(fs::exists(out));
  // An integer key used to take 2.5 as 2.
  EXPECT_EQ(MonotagOutput("run " + rec.string() + " --out " + out.string() + " --set tracker.keyframe_min_inliers=2.5",
                          &printed),
            2);
  EXPECT_NE(printed.find("tracker.keyframe_min_inliers must be a whole number, got 2.5"), std::string::npos) << printed;
  EXPECT_EQ(MonotagOutput("run " + rec.string() + " --out " + out.string() + " --set tracker.orb_features=1e20",
                          &printed),
            2);
  EXPECT_NE(printed.find("tracker.orb_features is out of range"), std::string::npos) << printed;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(MonotagOutput("run " + rec.string() + " --out " + out.string() +
                              " --set tracker.refine_frames_held_points=-1",
                          &printed),
            2);
  EXPECT_NE(printed.find("tracker.refine_frames_held_points must be >= 0, got -1"), std::string::npos) << printed;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, AnEffectiveConfigReadsBackAsAProfile) {
  const fs::path first = Temp("profile_first"), second = Temp("profile_second");
  const fs::path rec = Recording();
  ASSERT_EQ(Monotag("run " + rec.string() + " --mode markers --set metric.assist_weight=0.1 --out " + first.string() +
                    " --force"),
            0);
  ASSERT_EQ(Monotag("run " + rec.string() + " --config " + (first / "effective_config.json").string() +
                    " --out " + second.string() + " --force"),
            0);
  EXPECT_EQ(ReadJson(first / "effective_config.json"), ReadJson(second / "effective_config.json"));
  EXPECT_EQ(ReadJson(second / "effective_config.json")["metric"]["assist_weight"], 0.1);
}

// --fps samples the same path at another rate: frame 2 at 60 Hz is frame 1 at 30 Hz.
TEST(Cli, SynthAtAnotherFrameRateSamplesTheSamePath) {
  const fs::path at30 = Temp("fps30"), at60 = Temp("fps60");
  ASSERT_EQ(Monotag("synth --scenario desk_loop --frames 2 --out " + at30.string() + " --force"), 0);
  ASSERT_EQ(Monotag("synth --scenario desk_loop --fps 60 --frames 3 --out " + at60.string() + " --force"), 0);
  const Trajectory slow = ReadTumTrajectory((at30 / "gt" / "camera.tum").string());
  const Trajectory fast = ReadTumTrajectory((at60 / "gt" / "camera.tum").string());
  ASSERT_EQ(slow.size(), 2u);
  ASSERT_EQ(fast.size(), 3u);
  EXPECT_EQ(fast[2].timestamp_ns, slow[1].timestamp_ns);
  EXPECT_LT((fast[2].world_from_body.translation - slow[1].world_from_body.translation).norm(), 1e-9);
  EXPECT_NEAR(NsToSeconds(fast[1].timestamp_ns), 1.0 / 60.0, 1e-9);
  std::string printed;
  ASSERT_EQ(MonotagOutput("synth --scenario desk_loop --fps 60 --print-scene", &printed), 0);
  EXPECT_NE(printed.find("\"frames\": 600"), std::string::npos);  // 10 s at 60 Hz
  EXPECT_EQ(Monotag("synth --scenario desk_loop --fps 0 --out " + Temp("fps0").string()), 2);
}

// `monotag calib camera` on OpenCV's four ChArUco photos: a calibration that --calib reads,
// a Kalibr camchain of the same camera, a report with the per-view errors, nothing
// replaced without --force, and a folder with no board in it refused.
TEST(Cli, CalibCameraWritesWhatARunReads) {
  const fs::path dir = Temp("calib_camera");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string photos = std::string(MONOTAG_DATA_DIR) + "/opencv_charuco/img_0*.jpg";
  const std::string command = "calib camera " + photos +
                              " --board charuco --squares 5x7 --square-m 0.04 --marker-m 0.02 --dictionary DICT_6X6_250"
                              " --model radtan --out " + (dir / "camera.yaml").string() + " --kalibr " +
                              (dir / "camchain.yaml").string() + " --json " + (dir / "report.json").string() +
                              " --coverage " + (dir / "coverage.png").string();
  ASSERT_EQ(Monotag(command), 0);
  const nlohmann::json report = ReadJson(dir / "report.json");
  EXPECT_LT(report["rms_px"].get<double>(), 0.3);
  EXPECT_EQ(report["views"].size(), 4u);
  EXPECT_EQ(report["views_used"], 4);
  for (const auto& view : report["views"]) EXPECT_GT(view["rms_px"].get<double>(), 0.0);
  EXPECT_TRUE(fs::file_size(dir / "coverage.png") > 0);
  std::string printed;
  ASSERT_EQ(MonotagOutput("calib camera " + photos + " --out " + (dir / "camera.yaml").string(), &printed), 3);
  EXPECT_NE(printed.find("--force"), std::string::npos) << printed;

  // Both files carry the same camera (k3 fixed for Kalibr) and a run reads either.
  const fs::path rec = Recording();
  for (const char* file : {"camera.yaml", "camchain.yaml"}) {
    const fs::path out = Temp(std::string("calib_run_") + file);
    std::string log;
    EXPECT_EQ(MonotagOutput("run " + rec.string() + " --mode markers --calib " + (dir / file).string() + " --out " +
                                out.string() + " --force",
                            &log),
              0)
        << log;
  }
  const fs::path empty = dir / "no_board";
  fs::create_directories(empty);
  fs::copy_file(std::string(MONOTAG_DATA_DIR) + "/opencv_charuco/singlemarkersoriginal.jpg", empty / "markers.jpg");
  ASSERT_EQ(MonotagOutput("calib camera " + empty.string() + " --out " + (dir / "none.yaml").string(), &printed), 2);
  EXPECT_NE(printed.find("found in 0 of 1 images"), std::string::npos) << printed;
}

}  // namespace
}  // namespace monotag
