#include <gtest/gtest.h>

#include <filesystem>
#include <functional>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/staged_directory.h"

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

fs::path FreshFolder(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / name;
  fs::remove_all(dir);
  fs::remove_all(dir.string() + ".partial");
  fs::remove(dir.string() + ".lock");
  return dir;
}

void ExpectRefused(const std::function<void()>& run, const std::string& words) {
  try {
    run();
    ADD_FAILURE() << "not refused: expected '" << words << "'";
  } catch (const IoError& error) {
    EXPECT_NE(std::string(error.what()).find(words), std::string::npos) << error.what();
  }
}

// `--out prev/` is the folder prev: with --force the old results are replaced, and nothing
// is left in prev/.partial (it lost both the new and the old results).
TEST(FileIo, ATrailingSlashNamesTheSameFolder) {
  const fs::path dir = FreshFolder("monotag_slash_test");
  fs::create_directories(dir);
  WriteFileAtomically((dir / "old.txt").string(), "old");
  ExpectRefused([&] { StagedDirectory(dir.string() + "/", false); }, "exists and is not empty");
  EXPECT_TRUE(fs::exists(dir / "old.txt"));
  StagedDirectory staged(dir.string() + "/", true);
  EXPECT_EQ(staged.path(), dir.string() + ".partial");
  WriteFileAtomically(staged.path() + "/new.txt", "new");
  staged.Commit();
  EXPECT_EQ(ReadTextFile((dir / "new.txt").string()), "new");
  EXPECT_FALSE(fs::exists(dir / "old.txt"));
  EXPECT_FALSE(fs::exists(dir / ".partial"));
  EXPECT_FALSE(fs::exists(dir / ".monotag-staging"));
  EXPECT_THROW(StagedDirectory("", true), ConfigError);  // a usage error, exit 2
  ExpectRefused([] { StagedDirectory(".", true); }, "does not name a folder");
}

// A second writer of the same output is refused while the first holds it.
TEST(FileIo, ASecondWriterIsRefused) {
  const fs::path dir = FreshFolder("monotag_lock_test");
  StagedDirectory first(dir.string(), false);
  WriteFileAtomically(first.path() + "/a.txt", "first");
  ExpectRefused([&] { StagedDirectory(dir.string(), true); }, "being written by another run");
  EXPECT_EQ(ReadTextFile(first.path() + "/a.txt"), "first");
  first.Commit();
  EXPECT_EQ(ReadTextFile((dir / "a.txt").string()), "first");
  StagedDirectory later(dir.string(), true);  // the lock went with the first writer
}

// Nothing the user owns goes without --force, and a file is never replaced by a folder.
TEST(FileIo, FilesAndForeignStagingFoldersAreKept) {
  const fs::path file = FreshFolder("monotag_file_test");
  WriteFileAtomically(file.string(), "");
  ExpectRefused([&] { StagedDirectory(file.string(), false); }, "is not a folder");
  ExpectRefused([&] { StagedDirectory(file.string(), true); }, "is not a folder");
  EXPECT_TRUE(fs::is_regular_file(file));
  fs::remove(file);
  const fs::path dir = FreshFolder("monotag_foreign_partial_test");
  fs::create_directories(dir.string() + ".partial");
  WriteFileAtomically(dir.string() + ".partial/mine.txt", "mine");
  ExpectRefused([&] { StagedDirectory(dir.string(), false); }, "not a staging folder");
  EXPECT_EQ(ReadTextFile(dir.string() + ".partial/mine.txt"), "mine");
  {
    StagedDirectory interrupted(dir.string(), true);  // --force replaces it
  }
  // An interrupted run's own staging folder is ours: the next run may replace it.
  StagedDirectory next(dir.string(), false);
  next.Commit();
}

// An output that is, contains or lies inside an input is refused, --force or not.
TEST(FileIo, AnOutputNeverCoversAnInput) {
  const fs::path rec = FreshFolder("monotag_input_test");
  fs::create_directories(rec / "images");
  WriteFileAtomically((rec / "images" / "0.png").string(), "pixels");
  ExpectRefused([&] { StagedDirectory(rec.string(), true, {rec.string()}); }, "is the input");
  ExpectRefused([&] { StagedDirectory(rec.parent_path().string() + "/./" + rec.filename().string() + "/", true, {rec.string()}); },
                "is the input");
  ExpectRefused([&] { StagedDirectory((rec / "out").string(), true, {rec.string()}); }, "is inside the input");
  ExpectRefused([&] { StagedDirectory(rec.string(), true, {(rec / "images" / "0.png").string()}); },
                "contains the input");
  EXPECT_EQ(ReadTextFile((rec / "images" / "0.png").string()), "pixels");
  StagedDirectory beside(rec.string() + "_out", true, {rec.string()});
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
