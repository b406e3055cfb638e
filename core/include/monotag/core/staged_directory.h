#pragma once
// A new output folder, written atomically and safely. Work happens in a sibling staging
// folder `OUT.partial/` that the caller fills; Commit() moves it into place. On the way:
//   - `OUT/` and `OUT` name the same folder; an empty path, `.` or `..` is refused;
//   - an existing OUT is replaced only with `force`, and only if it is a folder (a file at
//     OUT, even an empty one, is never replaced);
//   - a second writer of the same OUT is refused while the first runs (a lock on
//     `OUT.lock`, released by the kernel if the process dies);
//   - OUT equal to, inside or containing one of the run's inputs is refused, with or
//     without `force`: a run never deletes what it reads;
//   - a folder named `OUT.partial` that is not a staging folder of ours is removed only
//     with `force`. A staging folder left by an interrupted run keeps what it had written
//     until the next run into OUT starts.

#include <string>
#include <vector>

namespace monotag {

class StagedDirectory {
 public:
  // Throws IoError naming the path and the rule it breaks.
  StagedDirectory(const std::string& final_path, bool force, const std::vector<std::string>& inputs = {});
  ~StagedDirectory();
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;

  const std::string& path() const { return staging_path_; }
  const std::string& final_path() const { return final_path_; }
  void Commit();

 private:
  std::string final_path_;
  std::string staging_path_;
  std::string lock_path_;
  int lock_fd_ = -1;
  bool force_;
};

}  // namespace monotag
