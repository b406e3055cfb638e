#pragma once
// The one frame loop of `monotag run`, for every mode: frames of the range in input order,
// each prepared by the front end (reading, marker detection and admission, and in the SLAM
// modes ORB extraction) and then consumed. With two or more threads decoding and the front
// end run ahead of the consumer on threads of their own (kFramesDecodedAhead and
// kFramesAhead frames; joined in frame order, so the output is the same bytes for any
// thread count). The first frame is prepared
// inline: it may create what the later ones need (the camera at the image's size).

#include <functional>
#include <optional>
#include <string>

#include "monotag/core/prefetch_queue.h"
#include "monotag/core/stopwatch.h"
#include "monotag/frontend/recording.h"
#include "monotag/run/progress.h"
#include "monotag/run/run_common.h"

namespace monotag {

// A keyframe's bundle adjustment takes as long as the front end needs for 5-6 frames: a
// queue of 4 stalled the front end then and left the tracker waiting afterwards (desk_loop
// orb 5.9 -> 5.5 s with 16; 64 gave no more).
constexpr int kFramesAhead = 16;
// Decoded images waiting for the front end: a few are enough to keep it fed (each is the
// whole image, 2 MB at 1600x1296).
constexpr int kFramesDecodedAhead = 3;

// Returns the seconds the consumer waited for the front end. `extract`, when given, is a
// second front-end stage on a thread of its own (in the SLAM modes ORB extraction, which
// reads nothing `prepare` keeps): prepare, extract and consume then overlap.
template <typename Item>
double ForEachFrame(FrameSource* frames, FrameRange range, int threads, const std::string& label,
                    const std::function<Item(RecordingFrame*)>& prepare,
                    const std::function<void(Item*)>& consume,
                    const std::function<void(Item*)>& extract = nullptr) {
  const int64_t count = frames->frame_count();
  const auto read = [&]() -> std::optional<RecordingFrame> {
    RecordingFrame frame;
    do {
      if (!frames->Next(&frame)) return std::nullopt;
    } while (frame.index < range.first);
    if (range.end >= 0 && frame.index >= range.end) return std::nullopt;
    return frame;
  };
  const auto next = [&]() -> std::optional<Item> {
    std::optional<RecordingFrame> frame = read();
    if (!frame) return std::nullopt;
    Item item = prepare(&*frame);
    if (extract) extract(&item);
    return item;
  };
  Progress progress(label);
  double waiting_s = 0.0;
  std::optional<Item> current = next();
  // Two stages ahead of the consumer, each on its own thread and in order: decoding the
  // next frames (a large PNG or video frame takes as long as its markers and ORB), and
  // preparing them.
  std::optional<PrefetchQueue<RecordingFrame>> decoded;
  std::optional<PrefetchQueue<Item>> prepared, ahead;
  if (current && threads >= 2) {
    decoded.emplace(read, kFramesDecodedAhead);
    const auto prepare_next = [&]() -> std::optional<Item> {
      std::optional<RecordingFrame> frame = decoded->Next();
      if (!frame) return std::nullopt;
      return prepare(&*frame);
    };
    if (extract) {
      prepared.emplace(prepare_next, kFramesDecodedAhead);
      ahead.emplace(
          [&]() -> std::optional<Item> {
            std::optional<Item> item = prepared->Next();
            if (item) extract(&*item);
            return item;
          },
          kFramesAhead);
    } else {
      ahead.emplace(prepare_next, kFramesAhead);
    }
  }
  int64_t done = range.first;
  while (current) {
    consume(&*current);
    progress.Update(static_cast<int>(++done), static_cast<int>(range.end >= 0 ? range.end : count));
    const Stopwatch wait;
    current = ahead ? ahead->Next() : next();
    if (ahead) waiting_s += wait.Seconds();
  }
  ahead.reset();  // each stage reads the one before: the last stops first
  prepared.reset();
  decoded.reset();
  progress.Finish();
  return waiting_s;
}

}  // namespace monotag
