#pragma once
// The observation cache: per-frame detections and admission results kept in
// OUT/observations.jsonl and reused by the next run into the same folder (or from the
// OUT.partial folder an interrupted run left) when the detector, admission, camera and
// marker configuration are unchanged (the key) and the frame's pixels hash the same.

#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "monotag/core/image.h"
#include "monotag/frontend/marker_admission.h"

namespace monotag {

std::string ImageHash(const Image& image);

class ObservationCache {
 public:
  // Reads whatever usable entries exist; a missing or foreign file is simply no cache.
  ObservationCache(const std::string& out_path, const std::string& key);
  // The cached admitted markers of `frame` if its pixels are unchanged, else nullptr.
  const std::vector<AdmittedMarker>* Find(int64_t frame, const std::string& image_hash) const;
  size_t size() const { return entries_.size(); }

 private:
  struct Entry {
    std::string image_hash;
    std::vector<AdmittedMarker> markers;
  };
  std::map<int64_t, Entry> entries_;
};

class ObservationWriter {
 public:
  ObservationWriter(const std::string& path, const std::string& key);
  // Written and flushed per frame: an interrupted run keeps what it had detected.
  void Append(int64_t frame, const std::string& image_hash, const std::vector<AdmittedMarker>& markers);

 private:
  std::ofstream out_;
};

}  // namespace monotag
