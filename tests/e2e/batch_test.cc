// `monotag batch`: three recordings through GNU parallel into one folder each and a
// summary table; a second call skips what is finished; --slurm writes a job array of one
// task per recording; a recording that fails is named and the others still finish.
#include <gtest/gtest.h>

#include "e2e_support.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;
using e2e::Monotag;
using e2e::MonotagOutput;

fs::path Temp(const std::string& name) { return e2e::TempPath("monotag_batch_", name); }

TEST(Batch, ThreeRecordingsWithGnuParallelAndASlurmArray) {
  if (std::system("command -v parallel > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "GNU parallel is not installed (scripts/setup.sh installs it)";
  const fs::path dir = Temp("work");
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const int seed : {1, 2, 3})
    ASSERT_EQ(Monotag("synth --scenario desk_loop --seed " + std::to_string(seed) + " --frames 15 --out " +
                      (dir / ("rec" + std::to_string(seed))).string()),
              0);
  WriteFileAtomically((dir / "list.txt").string(), "# three takes\nrec1\nrec2\nrec3\n");
  const std::string batch = "batch " + (dir / "list.txt").string() + " --out " + (dir / "out").string();
  ASSERT_EQ(Monotag(batch + " --jobs 2"), 0);
  const nlohmann::json summary = e2e::ReadJson(dir / "out" / "summary.json");
  ASSERT_EQ(summary["recordings"].size(), 3u);
  for (const auto& r : summary["recordings"]) {
    EXPECT_EQ(r["status"], "done") << r.dump();
    EXPECT_EQ(r["frames"], 15);
    EXPECT_TRUE(fs::exists(dir / "out" / "runs" / r["name"].get<std::string>() / "frames.jsonl"));
  }
  const std::string table = ReadTextFile((dir / "out" / "summary.md").string());
  for (const char* name : {"| rec1 | done |", "| rec2 | done |", "| rec3 | done |"})
    EXPECT_NE(table.find(name), std::string::npos) << table;
  // Resumable: finished outputs are not run again.
  const auto before = fs::last_write_time(dir / "out" / "runs" / "rec2" / "summary.json");
  ASSERT_EQ(Monotag(batch + " --jobs 2"), 0);
  EXPECT_EQ(fs::last_write_time(dir / "out" / "runs" / "rec2" / "summary.json"), before);
  // Slurm: one array task per recording, each the same resumable line.
  ASSERT_EQ(Monotag(batch + " --slurm --cpus-per-task 1 --mem-gb 2"), 0);
  const std::string script = ReadTextFile((dir / "out" / "batch.sbatch").string());
  EXPECT_NE(script.find("#SBATCH --array=1-3"), std::string::npos) << script;
  EXPECT_NE(script.find("#SBATCH --cpus-per-task=1"), std::string::npos);
  EXPECT_NE(script.find("SLURM_ARRAY_TASK_ID"), std::string::npos);
}

TEST(Batch, AFailedRecordingIsNamedAndTheOthersFinish) {
  if (std::system("command -v parallel > /dev/null 2>&1") != 0) GTEST_SKIP() << "GNU parallel is not installed";
  const fs::path dir = Temp("failing");
  fs::remove_all(dir);
  fs::create_directories(dir);
  ASSERT_EQ(Monotag("synth --scenario desk_loop --frames 10 --out " + (dir / "good").string()), 0);
  ASSERT_EQ(Monotag("synth --scenario desk_loop --frames 10 --out " + (dir / "broken").string()), 0);
  WriteFileAtomically((dir / "broken" / "images" / "000003.png").string(), "not an image");
  const nlohmann::json manifest = {{"schema", "monotag.batch/1"},
                                   {"recordings", {{{"name", "good"}, {"input", "good"}, {"mode", "markers"}},
                                                   {{"name", "broken"}, {"input", "broken"}, {"mode", "markers"}}}}};
  WriteFileAtomically((dir / "batch.json").string(), manifest.dump());
  std::string printed;
  EXPECT_EQ(MonotagOutput("batch " + (dir / "batch.json").string() + " --out " + (dir / "out").string(), &printed), 1);
  EXPECT_NE(printed.find("1 recording(s) failed: broken"), std::string::npos) << printed;
  EXPECT_TRUE(fs::exists(dir / "out" / "runs" / "good" / "summary.json"));
  EXPECT_EQ(MonotagOutput("batch " + (dir / "batch.json").string() + " --out " + (dir / "good").string(), &printed), 3)
      << "an output folder inside an input";
  WriteFileAtomically((dir / "missing.txt").string(), "nowhere\n");
  EXPECT_EQ(Monotag("batch " + (dir / "missing.txt").string() + " --out " + (dir / "out2").string()), 3);
}

}  // namespace
}  // namespace monotag
