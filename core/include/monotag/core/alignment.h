#pragma once
// Least-squares alignment of corresponding point sets (Umeyama 1991).

#include <optional>
#include <vector>

#include "monotag/core/sim3.h"

namespace monotag {

// Finds target_from_source minimising sum |target_i - T * source_i|^2. With
// `estimate_scale` false the result is rigid (scale 1). Returns nullopt for fewer than
// three points or a degenerate (collinear) configuration when rotation is unobservable.
std::optional<Sim3d> AlignUmeyama(const std::vector<Eigen::Vector3d>& source,
                                  const std::vector<Eigen::Vector3d>& target, bool estimate_scale);

}  // namespace monotag
