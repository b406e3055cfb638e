#pragma once

namespace CLI {
class App;
}

namespace monotag::cli {
// `monotag synth`: renders a built-in scenario or a scene file into a recording folder.
void AddSynthCommand(CLI::App* app);
}  // namespace monotag::cli
