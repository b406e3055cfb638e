#pragma once
// What the end-to-end tests share: running the `monotag` binary, temporary paths, JSON.

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "monotag/core/file_io.h"

namespace monotag::e2e {

// Runs `monotag -v 0 ARGUMENTS` quietly; returns its exit code (-1 if it did not exit).
inline int Monotag(const std::string& arguments) {
  const std::string command = std::string(MONOTAG_BINARY) + " -v 0 " + arguments + " > /dev/null 2>&1";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// As Monotag(), keeping what it printed (stdout and stderr) in *output.
inline int MonotagOutput(const std::string& arguments, std::string* output) {
  // One file per process and call: ctest runs tests of this executable side by side.
  static int calls = 0;
  const std::filesystem::path log = std::filesystem::temp_directory_path() /
                                    ("monotag_e2e_output_" + std::to_string(::getpid()) + "_" +
                                     std::to_string(calls++) + ".txt");
  const std::string command = std::string(MONOTAG_BINARY) + " -v 0 " + arguments + " > " + log.string() + " 2>&1";
  const int status = std::system(command.c_str());
  *output = ReadTextFile(log.string());
  std::filesystem::remove(log);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Replaces frames [first, last) of a recording folder's images/ by the black 640x480 fixture.
inline void BlackenFrames(const std::filesystem::path& recording, int first, int last) {
  for (int f = first; f < last; ++f) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06d.png", f);
    std::filesystem::copy_file(std::filesystem::path(MONOTAG_SOURCE_DIR) / "data" / "fixtures" / "black_640x480.png",
                               recording / "images" / name, std::filesystem::copy_options::overwrite_existing);
  }
}

// A recording made of another one's frames in a new order: `sources` names, for each new
// frame, the recording's frame it shows (-1: the black fixture), at 30 fps. The ground truth
// follows the frames it shows (none for black frames).
inline void SplicedRecording(const std::filesystem::path& from, const std::filesystem::path& to,
                             const std::vector<int>& sources) {
  namespace fs = std::filesystem;
  fs::remove_all(to);
  fs::create_directories(to / "images");
  fs::create_directories(to / "gt");
  for (const char* file : {"camera.yaml", "markers.json"}) fs::copy_file(from / file, to / file);
  std::vector<std::string> truth;  // the source's ground-truth rows without their timestamps
  ForEachDataLine((from / "gt" / "camera.tum").string(), [&](const std::string& line, int) {
    truth.push_back(line.substr(line.find(' ')));
  });
  const auto image = [](int index) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06d.png", index);
    return std::string(name);
  };
  std::string stamps, spliced_truth;
  for (int i = 0; i < static_cast<int>(sources.size()); ++i) {
    const int source = sources[i];
    fs::copy_file(source < 0 ? fs::path(MONOTAG_SOURCE_DIR) / "data" / "fixtures" / "black_640x480.png"
                             : from / "images" / image(source),
                  to / "images" / image(i));
    char stamp[64];
    std::snprintf(stamp, sizeof(stamp), "%.9f", i / 30.0);
    stamps += std::to_string(i) + " " + stamp + "\n";
    if (source >= 0) spliced_truth += stamp + truth.at(static_cast<size_t>(source)) + "\n";
  }
  WriteFileAtomically((to / "timestamps.txt").string(), stamps);
  WriteFileAtomically((to / "gt" / "camera.tum").string(), spliced_truth);
  WriteFileAtomically((to / "recording.json").string(),
                      R"({"schema":"monotag.recording/1","video":"images/","timestamps":"timestamps.txt",)"
                      R"("camera":"camera.yaml","markers":"markers.json","fps":30})");
}

// A fixture several tests share: ctest runs them side by side, so the first to take the
// lock makes it and the others wait, then reuse it. `ready` exists once it is complete.
// The lock lies in the temporary folder, not beside `ready`: that folder may not exist yet
// (a lock that cannot be created locks nothing).
inline void MakeSharedFixture(const std::filesystem::path& ready, const std::function<void()>& make) {
  std::string name = ready.string();
  for (char& c : name)
    if (c == '/') c = '_';
  const std::string lock = (std::filesystem::temp_directory_path() / ("monotag_fixture" + name + ".lock")).string();
  const int fd = ::open(lock.c_str(), O_CREAT | O_RDWR, 0644);
  if (fd >= 0) ::flock(fd, LOCK_EX);
  if (!std::filesystem::exists(ready)) make();
  if (fd >= 0) ::close(fd);  // releases the lock
}

inline std::filesystem::path TempPath(const std::string& prefix, const std::string& name) {
  return std::filesystem::temp_directory_path() / (prefix + name);
}

inline nlohmann::json ReadJson(const std::filesystem::path& path) {
  return nlohmann::json::parse(ReadTextFile(path.string()));
}

inline std::vector<nlohmann::json> ReadJsonLines(const std::filesystem::path& path) {
  std::vector<nlohmann::json> lines;
  ForEachDataLine(path.string(), [&](const std::string& line, int) { lines.push_back(nlohmann::json::parse(line)); });
  return lines;
}

}  // namespace monotag::e2e
