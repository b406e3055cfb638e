#pragma once

namespace CLI {
class App;
}

namespace monotag::cli {
// `monotag run`: the main job (modes full, orb and markers; tools/run does the work).
void AddRunCommand(CLI::App* app);
}  // namespace monotag::cli
