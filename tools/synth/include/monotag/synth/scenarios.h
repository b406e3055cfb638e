#pragma once
// Built-in scenarios (docs/synthetic.md): desk_loop, two_stations (+ _low_parallax), wrist_static, wrist_dynamic,
// low_texture, no_markers, marker_sizes, room_loop, marker_board,
// late_markers, room_walk (+ _two_desks).

#include <string>
#include <vector>

#include "monotag/synth/scene.h"

namespace monotag::synth {

std::vector<std::string> ScenarioNames();
// Throws ConfigError listing the known names for an unknown one.
Scene MakeScenario(const std::string& name, uint32_t seed);

}  // namespace monotag::synth
