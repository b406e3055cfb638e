// `monotag export`: each format read back by what reads it elsewhere. EuRoC and TUM through
// `monotag eval` (the export as the reference of its own run: ATE 0), KITTI line by line,
// the COLMAP model through Debian's `colmap model_converter`, the HDF5 file through h5py
// against frames.jsonl (wrists included), PLY by its vertex count; and refusals.
#include <gtest/gtest.h>

#include <fstream>

#include "e2e_support.h"
#include "monotag/core/json_geometry.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;
using e2e::Monotag;
using e2e::MonotagOutput;

fs::path Temp(const std::string& name) { return e2e::TempPath("monotag_export_", name); }

// desk_loop's first 90 frames in mode full, with its Atlas saved.
struct ExportedRun {
  fs::path rec = Temp("rec"), out = Temp("run"), atlas = Temp("run.atlas");
  ExportedRun() {
    e2e::MakeSharedFixture(out / "summary.json", [&] {
      EXPECT_EQ(Monotag("synth --scenario desk_loop --frames 90 --out " + rec.string() + " --force"), 0);
      EXPECT_EQ(Monotag("run " + rec.string() + " --out " + out.string() + " --atlas-out " + atlas.string() + " --force"),
                0);
    });
  }
  fs::path Export(const std::string& format) const {
    const fs::path folder = Temp(format);
    EXPECT_EQ(Monotag("export " + out.string() + " --format " + format + " --atlas " + atlas.string() + " --out " +
                      folder.string() + " --force"),
              0);
    return folder;
  }
};

std::vector<std::string> Lines(const fs::path& path) {
  std::vector<std::string> lines;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line[0] != '#') lines.push_back(line);
  return lines;
}

double SelfAte(const ExportedRun& run, const fs::path& reference) {
  const fs::path report = Temp("self_report.json");
  EXPECT_EQ(Monotag("eval --est " + run.out.string() + " --ref " + reference.string() + " --json " + report.string() +
                    " --force"),
            0);
  const nlohmann::json primary = e2e::ReadJson(report)["primary"];
  EXPECT_EQ(primary["frames"], 90);
  return primary["ate_rmse_m"].get<double>();
}

TEST(Export, TumAndEurocAreTheRunsOwnTrajectory) {
  const ExportedRun run;
  EXPECT_LT(SelfAte(run, run.Export("euroc") / "map_0.csv"), 1e-6);
  EXPECT_LT(SelfAte(run, run.Export("tum") / "map_0.tum"), 1e-6);
}

TEST(Export, KittiHoldsTheValidPosesWithTheirTimes) {
  const ExportedRun run;
  const fs::path kitti = run.Export("kitti");
  const auto poses = Lines(kitti / "map_0.txt"), times = Lines(kitti / "map_0.times.txt");
  ASSERT_EQ(poses.size(), 90u);
  ASSERT_EQ(times.size(), 90u);
  const auto records = e2e::ReadJsonLines(run.out / "frames.jsonl");
  const Rigid3d first = PoseFromJson(records[0]["camera"]["world_from_camera"], "frame 0");
  std::istringstream row(poses[0]);
  Eigen::Matrix<double, 3, 4> m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) row >> m(r, c);
  EXPECT_LT((m - first.ToMatrix3x4()).norm(), 1e-6);
  EXPECT_EQ(times[0].substr(0, 2), "0 ");
}

TEST(Export, ColmapReadsTheModel) {
  const ExportedRun run;
  const fs::path model = run.Export("colmap") / "map_0", binary = Temp("colmap_binary");
  fs::remove_all(binary);
  fs::create_directories(binary);
  if (std::system("command -v colmap > /dev/null 2>&1") != 0) GTEST_SKIP() << "colmap is not installed (scripts/setup.sh installs it)";
  const std::string colmap = "QT_QPA_PLATFORM=offscreen colmap ";
  ASSERT_EQ(std::system((colmap + "model_converter --input_path " + model.string() + " --output_path " +
                         binary.string() + " --output_type BIN > /dev/null 2>&1")
                            .c_str()),
            0);
  for (const char* file : {"cameras.bin", "images.bin", "points3D.bin"}) EXPECT_TRUE(fs::exists(binary / file)) << file;
  const fs::path analysis = Temp("colmap_analysis.txt");
  ASSERT_EQ(std::system((colmap + "model_analyzer --path " + binary.string() + " > " + analysis.string() + " 2>&1").c_str()),
            0);
  const std::string text = ReadTextFile(analysis.string());
  const nlohmann::json summary = e2e::ReadJson(run.out / "summary.json");
  const int keyframes = summary["maps"][0]["keyframes"].get<int>();
  EXPECT_NE(text.find("Registered images: " + std::to_string(keyframes)), std::string::npos) << text;
  const size_t error = text.find("Mean reprojection error: ");
  ASSERT_NE(error, std::string::npos);
  EXPECT_LT(std::stod(text.substr(error + 25)), 2.0) << "the model's points reproject onto its keypoints";
}

TEST(Export, Hdf5AgreesWithTheFrameRecordsWristsIncluded) {
  const ExportedRun run;
  const std::string check = std::string("/usr/bin/python3 ") + MONOTAG_SOURCE_DIR + "/tests/export/check_hdf5.py ";
  std::string printed;
  ASSERT_EQ(std::system((check + run.out.string() + " " + (run.Export("hdf5") / "demo.hdf5").string()).c_str()), 0);
  // A run with a wrist constellation: its masks and poses too.
  const fs::path rec = Temp("wrist_rec"), out = Temp("wrist_run"), folder = Temp("wrist_hdf5");
  ASSERT_EQ(Monotag("synth --scenario wrist_dynamic --frames 40 --out " + rec.string() + " --force"), 0);
  ASSERT_EQ(Monotag("run " + rec.string() + " --out " + out.string() + " --force"), 0);
  ASSERT_EQ(Monotag("export " + out.string() + " --format hdf5 --out " + folder.string() + " --force"), 0);
  ASSERT_EQ(MonotagOutput("export " + out.string() + " --format hdf5 --out " + folder.string(), &printed), 3)
      << "an existing export is replaced only with --force";
  const std::string command = check + out.string() + " " + (folder / "demo.hdf5").string() + " > " +
                              Temp("check.txt").string() + " 2>&1";
  EXPECT_EQ(std::system(command.c_str()), 0) << ReadTextFile(Temp("check.txt").string());
  EXPECT_NE(ReadTextFile(Temp("check.txt").string()).find("1 wrist(s)"), std::string::npos);
}

TEST(Export, PlyHoldsEveryPointAndTheAnchorCorners) {
  const ExportedRun run;
  const std::string ply = ReadTextFile((run.Export("ply") / "map_0.ply").string());
  const nlohmann::json map = e2e::ReadJson(run.out / "summary.json")["maps"][0];
  const int vertices = map["map_points"].get<int>() + 4 * map["registered_anchors"].get<int>();
  EXPECT_NE(ply.find("element vertex " + std::to_string(vertices) + "\n"), std::string::npos) << ply.substr(0, 300);
}

TEST(Export, MapFormatsNeedTheAtlasAndBadRunsAreNamed) {
  const ExportedRun run;
  std::string printed;
  EXPECT_EQ(MonotagOutput("export " + run.out.string() + " --format colmap --out " + Temp("no_atlas").string(), &printed), 2);
  EXPECT_NE(printed.find("--atlas-out"), std::string::npos) << printed;
  EXPECT_EQ(MonotagOutput("export " + run.rec.string() + " --format tum --out " + Temp("not_a_run").string(), &printed), 3);
  EXPECT_NE(printed.find("not the output of a finished run"), std::string::npos) << printed;
  EXPECT_FALSE(fs::exists(Temp("not_a_run")));
}

}  // namespace
}  // namespace monotag
