#pragma once
// A benchmark suite (schema monotag.bench_suite/1, docs/evaluation.md): recordings (a path,
// or a built-in scenario rendered on the spot), each with its reference, its run settings
// and its tolerances against a stored baseline.

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "monotag/eval/reference.h"

namespace monotag::cli {

struct BenchReference {
  std::string path;           // TUM or EuRoC csv; empty: the scenario's own ground truth
  eval::ReferenceModel model;  // body poses -> camera poses, offset, largest gap
};

struct BenchEntry {
  std::string name;
  std::string recording;  // a path (relative to the suite file), or empty with a scenario
  std::string scenario;   // a built-in scenario, rendered into DIR/recordings/<name>
  int seed = 1;
  int frames = 0;         // 0: the scenario's
  double odometry_hz = 0.0;  // a scenario rendered with device odometry (gt/odometry.tum) at this rate
  std::string mode = "full";
  std::vector<std::string> sets;  // key=value, as `monotag run --set`
  // For a scenario, a relative reference path lies inside its rendering (gt/odometry.tum).
  BenchReference reference;
  // Allowed change against the baseline: errors may grow by this many mm, shares may
  // drop by this much, time × video may grow by this factor; absent: not checked.
  std::map<std::string, double> tolerances;
};

struct BenchSuite {
  std::string path;
  std::string baseline;  // resolved path; empty: no comparison
  std::vector<BenchEntry> entries;
};

// Throws ConfigError naming the entry and key (unknown keys, missing fields, names used twice).
BenchSuite ReadBenchSuite(const std::string& path);

// The stored metrics of a baseline file (schema monotag.bench_baseline/1), by entry name;
// throws ConfigError naming the file when it is not one.
nlohmann::json ReadBenchBaseline(const std::string& path);

}  // namespace monotag::cli
