#pragma once

namespace CLI {
class App;
}

namespace monotag::cli {

// `monotag replay OUT --video FILE`: a run drawn over its input, at the input's frame rate.
void AddReplayCommand(CLI::App* app);

}  // namespace monotag::cli
