// Output safety end to end: a trailing slash on --out, an output that would cover the
// input, and a second writer of the same output (issue 21, defects 1-3).
#include <gtest/gtest.h>

#include "e2e_support.h"
#include "monotag/core/staged_directory.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;
using e2e::Monotag;
using e2e::MonotagOutput;

fs::path Temp(const std::string& name) { return e2e::TempPath("monotag_safety_", name); }

fs::path Recording(const std::string& name) {
  const fs::path rec = Temp(name);
  EXPECT_EQ(Monotag("synth --scenario desk_loop --frames 8 --out " + rec.string() + " --force"), 0);
  return rec;
}

size_t CountFiles(const fs::path& dir) {
  size_t n = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) n += entry.is_regular_file();
  return n;
}

TEST(OutputSafety, ATrailingSlashKeepsTheResultsWhereAsked) {
  const fs::path rec = Recording("slash_rec"), out = Temp("slash_out");
  fs::remove_all(out);
  ASSERT_EQ(Monotag("run " + rec.string() + " --mode markers --out " + out.string() + "/"), 0);
  ASSERT_EQ(Monotag("run " + rec.string() + " --mode markers --out " + out.string() + "/ --force"), 0);
  EXPECT_TRUE(fs::exists(out / "frames.jsonl"));
  EXPECT_FALSE(fs::exists(out / ".partial"));
  EXPECT_FALSE(fs::exists(out.string() + ".partial"));
}

TEST(OutputSafety, AnOutputCoveringTheInputIsRefusedEvenWithForce) {
  const fs::path rec = Recording("cover_rec");
  const size_t files = CountFiles(rec);
  std::string printed;
  EXPECT_EQ(MonotagOutput("run " + rec.string() + " --out " + rec.string() + " --force", &printed), 3);
  EXPECT_NE(printed.find("is the input"), std::string::npos) << printed;
  EXPECT_EQ(MonotagOutput("run " + rec.string() + " --out " + (rec / "out").string() + " --force", &printed), 3);
  EXPECT_NE(printed.find("is inside the input"), std::string::npos) << printed;
  EXPECT_EQ(MonotagOutput("run " + rec.string() + " --out " + rec.parent_path().string() + " --force", &printed), 3);
  EXPECT_EQ(CountFiles(rec), files);
  EXPECT_TRUE(fs::exists(rec / "gt" / "camera.tum"));
}

TEST(OutputSafety, ASecondWriterIsRefusedAndTheFirstOneKeepsItsOutput) {
  const fs::path rec = Recording("lock_rec"), out = Temp("lock_out");
  fs::remove_all(out);
  std::string printed;
  {
    StagedDirectory first(out.string(), false);  // a run writing OUT, as far as others can see
    EXPECT_EQ(MonotagOutput("run " + rec.string() + " --out " + out.string() + " --force", &printed), 3);
    EXPECT_NE(printed.find("being written by another run"), std::string::npos) << printed;
    EXPECT_FALSE(fs::exists(first.path() + "/frames.jsonl"));  // the second run wrote nothing there
  }
  EXPECT_EQ(Monotag("run " + rec.string() + " --mode markers --out " + out.string() + " --force"), 0);
}

}  // namespace
}  // namespace monotag
