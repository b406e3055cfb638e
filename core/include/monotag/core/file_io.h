#pragma once
// File helpers that keep outputs safe: atomic writes (temp file + rename) and output
// folders that are never overwritten without an explicit --force.

#include <functional>
#include <string>

namespace monotag {

std::string ReadTextFile(const std::string& path);  // throws IoError naming the file

// Calls `visit(line, line_number)` for every line of a text file that is neither empty nor
// a '#' comment; numbers count from 1 and a trailing '\r' is dropped.
void ForEachDataLine(const std::string& path, const std::function<void(const std::string&, int)>& visit);

// Writes to `path.tmp-<pid>` then renames over `path`, so readers never see half a file.
void WriteFileAtomically(const std::string& path, const std::string& content);

// Creates `path` (and parents). If it exists and is not empty: throws IoError unless
// `force`, in which case its contents are removed first.
void PrepareOutputDirectory(const std::string& path, bool force);

// Writes a new folder atomically: work happens in a sibling staging folder that the
// caller fills, then Commit() swaps it into place (removing the old one under --force).
// A staging folder left by an interrupted run keeps whatever had been written.
class StagedDirectory {
 public:
  StagedDirectory(const std::string& final_path, bool force);
  const std::string& path() const { return staging_path_; }
  void Commit();

 private:
  std::string final_path_;
  std::string staging_path_;
  bool force_;
};

}  // namespace monotag
