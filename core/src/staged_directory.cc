#include "monotag/core/staged_directory.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"

namespace monotag {
namespace fs = std::filesystem;
namespace {

// Written into every staging folder: what tells ours from a user's folder of that name.
constexpr const char* kStagingTag = ".monotag-staging";

// `prev/` and `prev` are one folder; `a/./b` is `a/b`.
fs::path OutputFolder(const std::string& given) {
  if (given.empty()) throw ConfigError("output path is empty: give --out FOLDER");
  fs::path path = fs::path(given).lexically_normal();
  if (path.filename().empty()) path = path.parent_path();
  if (path.empty() || path.filename() == "." || path.filename() == ".." || path == path.root_path())
    throw IoError("output '" + given + "' does not name a folder of its own");
  return path;
}

void RefuseInputs(const fs::path& out, const std::vector<std::string>& inputs) {
  for (const std::string& input : inputs) {
    if (input.empty()) continue;
    const bool contains = PathIsWithin(input, out.string()), inside = PathIsWithin(out.string(), input);
    if (contains || inside)
      throw IoError("output '" + out.string() + "' " + (contains && inside ? "is" : contains ? "contains" : "is inside") +
                    " the input '" + input + "': choose an output folder apart from what the run reads");
  }
}

}  // namespace

StagedDirectory::StagedDirectory(const std::string& final_path, bool force, const std::vector<std::string>& inputs)
    : force_(force) {
  const fs::path final = OutputFolder(final_path);
  final_path_ = final.string();
  RefuseInputs(final, inputs);
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(final, ec);
  if (fs::exists(status)) {
    if (!fs::is_directory(status))
      throw IoError("output '" + final_path_ + "' exists and is not a folder (it is never replaced; remove it yourself)");
    if (!fs::is_empty(final, ec) && !force_)
      throw IoError("output folder '" + final_path_ + "' exists and is not empty (use --force)");
  }
  const fs::path parent = final.parent_path().empty() ? fs::path(".") : final.parent_path();
  fs::create_directories(parent, ec);
  // One writer at a time: the lock is taken before the staging folder is touched.
  lock_path_ = (parent / (final.filename().string() + ".lock")).string();
  lock_fd_ = ::open(lock_path_.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) throw IoError("cannot create the lock file '" + lock_path_ + "'");
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw IoError("output '" + final_path_ + "' is being written by another run (it holds '" + lock_path_ + "')");
  }
  staging_path_ = (parent / (final.filename().string() + ".partial")).string();
  if (fs::exists(fs::symlink_status(staging_path_, ec)) && !fs::exists(fs::path(staging_path_) / kStagingTag) &&
      !force_) {
    ::flock(lock_fd_, LOCK_UN);
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw IoError("'" + staging_path_ + "' exists and is not a staging folder of MonoTag's (use --force to replace it)");
  }
  PrepareOutputDirectory(staging_path_, /*force=*/true);
  WriteFileAtomically((fs::path(staging_path_) / kStagingTag).string(), "");
}

StagedDirectory::~StagedDirectory() {
  if (lock_fd_ < 0) return;
  ::flock(lock_fd_, LOCK_UN);
  ::close(lock_fd_);
}

void StagedDirectory::Commit() {
  std::error_code ec;
  fs::remove(fs::path(staging_path_) / kStagingTag, ec);
  const fs::file_status status = fs::symlink_status(final_path_, ec);
  if (fs::exists(status)) {
    if (!fs::is_directory(status))
      throw IoError("output '" + final_path_ + "' appeared during the run and is not a folder; results are in '" +
                    staging_path_ + "'");
    if (!fs::is_empty(final_path_, ec) && !force_)
      throw IoError("output folder '" + final_path_ + "' appeared during the run (use --force); results are in '" +
                    staging_path_ + "'");
    fs::remove_all(final_path_, ec);
    if (ec) throw IoError("cannot remove '" + final_path_ + "': " + ec.message());
  }
  fs::rename(staging_path_, final_path_, ec);
  if (ec) throw IoError("cannot move '" + staging_path_ + "' to '" + final_path_ + "': " + ec.message());
  // The lock file goes while it is still held: the next run creates its own.
  fs::remove(lock_path_, ec);
}

}  // namespace monotag
