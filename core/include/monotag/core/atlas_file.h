#pragma once
// The Atlas file (`monotag run --atlas-out` / `--atlas-in`, docs/atlas.md): every map of an
// Atlas with its keyframes (poses, keypoints, descriptors, tree, covisibility, loop edges,
// marker evidence), points, anchors, revision and metric state, plus what it was made
// with (camera, marker dictionary, ORB pyramid), so that a later recording of the same
// place localises in the same world. A versioned binary format: a 32-byte header (magic,
// version, payload size, FNV-1a checksum of the payload) and a little-endian payload.
// Frame anchors are not saved: they belong to the recording that made the Atlas (keyframes
// keep the index of the frame they were made from, in that recording).

#include <cstdint>
#include <optional>
#include <string>

#include "monotag/core/camera.h"
#include "monotag/core/map.h"

namespace monotag {

inline constexpr uint32_t kAtlasFileVersion = 1;

// What a saved Atlas was made with, checked against the run that loads it.
struct AtlasProvenance {
  std::optional<Camera> camera;
  std::string marker_dictionary;  // empty: made without markers (mode orb)
  int orb_levels = 0;  // octaves from full resolution: skipped first levels and the pyramid's
  double orb_scale_factor = 0.0;
  std::string made_from;        // the input of the run that wrote it
  std::string monotag_version;  // of the writer
};

struct LoadedAtlas {
  AtlasProvenance provenance;
  Atlas atlas;
  uint64_t file_bytes = 0;
  std::string checksum;  // hex
};

// The file's bytes (deterministic: the same Atlas gives the same bytes).
std::string EncodeAtlas(const Atlas& atlas, const AtlasProvenance& provenance);
void WriteAtlasFile(const std::string& path, const Atlas& atlas, const AtlasProvenance& provenance);

// Throws IoError (exit 3) naming the file and what is wrong: not an Atlas file, another
// format version, truncated, checksum mismatch, or contents that contradict themselves
// (ids that do not exist, observations that do not match, values out of range).
LoadedAtlas DecodeAtlas(const std::string& bytes, const std::string& name);
LoadedAtlas ReadAtlasFile(const std::string& path);

// Throws IoError when the run's camera, marker dictionary or ORB pyramid differ from the
// Atlas's (`dictionary` empty: the run uses no markers, any Atlas goes).
void CheckAtlasMatchesRun(const LoadedAtlas& loaded, const std::string& name, const Camera& camera,
                          const std::string& dictionary, int orb_levels, double orb_scale_factor);

}  // namespace monotag
