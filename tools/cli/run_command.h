#pragma once

namespace CLI {
class App;
}

namespace monotag::cli {
// `monotag run`: the main job. Today mode `markers` (marker-only metric reconstruction).
void AddRunCommand(CLI::App* app);
}  // namespace monotag::cli
