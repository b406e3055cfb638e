#pragma once
// A top-down (x-y) PNG of each map's aligned estimate over the reference.

#include <string>

#include "monotag/eval/evaluate.h"

namespace monotag::cli {

void WriteTopDownPlot(const eval::EvalReport& report, const std::string& path);

}  // namespace monotag::cli
