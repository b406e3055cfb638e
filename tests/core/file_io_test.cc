#include <gtest/gtest.h>

#include <filesystem>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;

TEST(FileIo, OutputFolderIsNeverOverwrittenWithoutForce) {
  const fs::path dir = fs::temp_directory_path() / "monotag_out_test";
  fs::remove_all(dir);
  PrepareOutputDirectory(dir.string(), false);
  WriteFileAtomically((dir / "keep.txt").string(), "precious");
  EXPECT_THROW(PrepareOutputDirectory(dir.string(), false), IoError);
  EXPECT_EQ(ReadTextFile((dir / "keep.txt").string()), "precious");
  PrepareOutputDirectory(dir.string(), true);
  EXPECT_FALSE(fs::exists(dir / "keep.txt"));
}

TEST(FileIo, StagedDirectoryAppearsOnlyOnCommit) {
  const fs::path dir = fs::temp_directory_path() / "monotag_staged_test";
  fs::remove_all(dir);
  {
    StagedDirectory staged(dir.string(), false);
    WriteFileAtomically(staged.path() + "/a.txt", "a");
    EXPECT_FALSE(fs::exists(dir));
    staged.Commit();
  }
  EXPECT_EQ(ReadTextFile((dir / "a.txt").string()), "a");
  EXPECT_THROW(StagedDirectory(dir.string(), false), IoError);
  StagedDirectory again(dir.string(), true);
  again.Commit();
  EXPECT_FALSE(fs::exists(dir / "a.txt"));
}

TEST(FileIo, MissingFileIsAnIoErrorNamingIt) {
  try {
    ReadTextFile("/nonexistent/monotag.txt");
    FAIL();
  } catch (const IoError& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent/monotag.txt"), std::string::npos);
  }
}

}  // namespace
}  // namespace monotag

#include "monotag/core/json_overrides.h"

namespace monotag {
namespace {

TEST(JsonOverrides, SetsTypedValuesAlongDottedPaths) {
  nlohmann::json config = {{"aruco", {{"fast", false}, {"corner_refinement", "edge_fit"}}}};
  ApplyOverrides(&config, {"aruco.fast=true", "aruco.corner_refinement=none", "apriltag.quad_decimate=1.5",
                           "tracker.ids=[1,2]"});
  EXPECT_EQ(config["aruco"]["fast"], true);
  EXPECT_EQ(config["aruco"]["corner_refinement"], "none");
  EXPECT_DOUBLE_EQ(config["apriltag"]["quad_decimate"].get<double>(), 1.5);
  EXPECT_EQ(config["tracker"]["ids"].size(), 2u);
  EXPECT_THROW(ApplyOverride(&config, "novalue"), ConfigError);
  EXPECT_THROW(ApplyOverride(&config, "aruco.fast.deeper=1"), ConfigError);
  EXPECT_THROW(ApplyOverride(&config, "aruco..x=1"), ConfigError);
}

}  // namespace
}  // namespace monotag
