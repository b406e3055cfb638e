#pragma once
// Lossless JSON form of an admitted marker (detection, gates, both pose hypotheses,
// covariance), used by the observation cache. Doubles are written with full precision so
// that a cached run gives the same bytes as a fresh one.

#include <nlohmann/json_fwd.hpp>

#include "monotag/frontend/marker_admission.h"

namespace monotag {

nlohmann::json AdmittedMarkerToJson(const AdmittedMarker& marker);
AdmittedMarker AdmittedMarkerFromJson(const nlohmann::json& json);  // throws IoError

}  // namespace monotag
