#include "observation_cache.h"

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/hash.h"
#include "monotag/core/logging.h"
#include "monotag/frontend/marker_observation_json.h"

#include <spdlog/spdlog.h>

namespace monotag {
namespace fs = std::filesystem;
namespace {
constexpr const char* kSchema = "monotag.observations/1";
}  // namespace

std::string ImageHash(const Image& image) {
  // FNV-1a over 8-byte words in four independent lanes: byte by byte, the multiply chain
  // cost 2 ms for a 1920x1080 frame (as much as decoding a quarter of it).
  constexpr uint64_t kPrime = 1099511628211ull;
  uint64_t lanes[4] = {14695981039346656037ull, 1, 2, 3};
  const uint8_t* bytes = image.pixels.data();
  const size_t words = image.pixels.size() / 8;
  for (size_t i = 0; i < words; ++i) {
    uint64_t word;
    std::memcpy(&word, bytes + 8 * i, 8);
    uint64_t& lane = lanes[i % 4];
    lane = (lane ^ word) * kPrime;
  }
  Fnv1aHash hash;
  const int header[3] = {image.width, image.height, image.channels};
  hash.Add(header, sizeof(header));
  hash.Add(lanes, sizeof(lanes));
  hash.Add(bytes + 8 * words, image.pixels.size() - 8 * words);
  return hash.hex();
}

ObservationCache::ObservationCache(const std::string& out_path, const std::string& key) {
  for (const std::string& candidate : {out_path + "/observations.jsonl", out_path + ".partial/observations.jsonl"}) {
    if (!fs::is_regular_file(candidate)) continue;
    std::istringstream in(ReadTextFile(candidate));
    std::string line;
    if (!std::getline(in, line)) continue;
    std::map<int64_t, Entry> entries;
    try {
      const nlohmann::json header = nlohmann::json::parse(line);
      if (header.value("schema", "") != kSchema || header.value("key", "") != key) continue;
      while (std::getline(in, line)) {
        if (line.empty()) continue;
        const nlohmann::json record = nlohmann::json::parse(line);
        Entry entry;
        entry.image_hash = record.at("image_hash").get<std::string>();
        for (const auto& m : record.at("markers")) entry.markers.push_back(AdmittedMarkerFromJson(m));
        entries[record.at("frame").get<int64_t>()] = std::move(entry);
      }
    } catch (const std::exception& error) {
      // A truncated last line from an interruption: keep what parsed before it.
      Log()->warn("observation cache '{}' stops early: {}", candidate, error.what());
    }
    if (entries.size() > entries_.size()) entries_ = std::move(entries);
  }
}

const std::vector<AdmittedMarker>* ObservationCache::Find(int64_t frame, const std::string& image_hash) const {
  const auto it = entries_.find(frame);
  if (it == entries_.end() || it->second.image_hash != image_hash) return nullptr;
  return &it->second.markers;
}

ObservationWriter::ObservationWriter(const std::string& path, const std::string& key) : out_(path) {
  if (!out_) throw IoError("cannot write '" + path + "'");
  out_ << nlohmann::json({{"schema", kSchema}, {"key", key}}).dump() << "\n";
}

void ObservationWriter::Append(int64_t frame, const std::string& image_hash, const std::vector<AdmittedMarker>& markers) {
  nlohmann::json list = nlohmann::json::array();
  for (const AdmittedMarker& m : markers) list.push_back(AdmittedMarkerToJson(m));
  out_ << nlohmann::json({{"frame", frame}, {"image_hash", image_hash}, {"markers", list}}).dump() << "\n";
  out_.flush();
}

}  // namespace monotag
