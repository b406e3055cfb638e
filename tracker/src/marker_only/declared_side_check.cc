#include "marker_only/declared_side_check.h"

#include <algorithm>
#include <cstdio>
#include <map>

#include "marker_side_fit.h"
#include "monotag/core/logging.h"

#include <spdlog/spdlog.h>

namespace monotag {
namespace {

bool Resolved(const AdmittedMarker& m) {
  return m.accepted && m.best() != nullptr && m.ambiguity == MarkerAmbiguity::kResolved;
}

struct PairMeasure {
  bool contradicted = false;
  double ratio = 1.0;  // the second marker's true / declared side, at the first one's scale
  size_t first_frame = 0;
};

struct Bookkeeping {
  std::map<std::pair<int, int>, PairMeasure> pairs;  // measurable pairs only (a < b)
  std::map<int, int> resolved;                       // resolved sightings per marker
  std::map<int, size_t> first_seen;
  std::map<int, double> side;
};

Bookkeeping MeasurePairs(const std::vector<FrameMarkers>& frames, double tolerance) {
  Bookkeeping book;
  std::map<std::pair<int, int>, std::vector<MarkerSideView>> views;
  std::map<std::pair<int, int>, size_t> first_frame;
  for (size_t f = 0; f < frames.size(); ++f) {
    std::vector<const AdmittedMarker*> resolved;
    for (const AdmittedMarker& m : frames[f].markers) {
      if (!Resolved(m)) continue;
      resolved.push_back(&m);
      ++book.resolved[m.detection.id];
      book.first_seen.emplace(m.detection.id, f);
      book.side[m.detection.id] = m.side_m;
    }
    for (const AdmittedMarker* a : resolved) {
      for (const AdmittedMarker* b : resolved) {
        if (a->detection.id >= b->detection.id) continue;
        // b's centre in a's frame: a_from_camera * (camera_from_b's translation).
        const Rigid3d a_from_camera = a->best()->camera_from_marker.Inverse();
        views[{a->detection.id, b->detection.id}].push_back(
            {a_from_camera.translation, a_from_camera.rotation * b->best()->camera_from_marker.translation});
        first_frame.emplace(std::make_pair(a->detection.id, b->detection.id), f);
      }
    }
  }
  for (const auto& [pair, list] : views) {
    const MarkerSideFit fit = FitMarkerSide(list);
    if (!std::isfinite(fit.ratio_sigma)) continue;  // not measurable from these views
    book.pairs[pair] = {SideContradicted(fit, tolerance), fit.ratio, first_frame[pair]};
  }
  return book;
}

}  // namespace

DeclaredSideCheck CheckDeclaredSides(const std::vector<FrameMarkers>& frames, double max_side_disagreement) {
  DeclaredSideCheck check;
  Bookkeeping book = MeasurePairs(frames, max_side_disagreement);
  while (true) {
    // Per marker still in: the pairs that contradict it and those that agree.
    std::map<int, int> bad, good;
    for (const auto& [pair, measure] : book.pairs) {
      if (check.refused.count(pair.first) || check.refused.count(pair.second)) continue;
      for (int id : {pair.first, pair.second}) (measure.contradicted ? bad : good)[id] += 1;
    }
    // The worst marker goes first; with two markers nothing tells which one is wrong: the
    // one seen less (then the one seen later, then the higher id) is left out.
    int worst = -1;
    const auto worse = [&](int a, int b) {
      if (bad[a] != bad[b]) return bad[a] > bad[b];
      if (book.resolved[a] != book.resolved[b]) return book.resolved[a] < book.resolved[b];
      if (book.first_seen[a] != book.first_seen[b]) return book.first_seen[a] > book.first_seen[b];
      return a > b;
    };
    for (const auto& [id, count] : bad)
      if (count > good[id] && (worst < 0 || worse(id, worst))) worst = id;
    if (worst < 0) break;
    SideContradiction contradiction;
    contradiction.id = worst;
    contradiction.declared_side_m = book.side[worst];
    std::vector<double> ratios;
    size_t first_frame = frames.size();
    for (const auto& [pair, measure] : book.pairs) {
      if (!measure.contradicted || (pair.first != worst && pair.second != worst)) continue;
      const int other = pair.first == worst ? pair.second : pair.first;
      if (check.refused.count(other)) continue;
      contradiction.against.push_back(other);
      ratios.push_back(pair.second == worst ? measure.ratio : 1.0 / measure.ratio);
      first_frame = std::min(first_frame, measure.first_frame);
    }
    std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
    contradiction.measured_side_m = ratios[ratios.size() / 2] * contradiction.declared_side_m;
    check.refused.insert(worst);

    std::string against;
    for (int id : contradiction.against) against += (against.empty() ? "" : ", ") + std::to_string(id);
    char text[320];
    std::snprintf(text, sizeof(text),
                  "marker %d: declared side %.4g m, but its views agree at %.4g m at the scale of marker(s) %s: left "
                  "out of the layout (a wrong side_m in markers.json%s)",
                  worst, contradiction.declared_side_m, contradiction.measured_side_m, against.c_str(),
                  contradiction.against.size() == 1 ? ", or the other marker's side is the wrong one" : "");
    Log()->warn("{}", text);
    const FrameMarkers& at = frames[first_frame];
    check.events.push_back({EventType::kAnchorSideContradicted, at.frame, at.timestamp_ns, "", text});
    check.contradictions.push_back(std::move(contradiction));
  }
  return check;
}

}  // namespace monotag
