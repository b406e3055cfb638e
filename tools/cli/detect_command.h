#pragma once

namespace CLI {
class App;
}

namespace monotag::cli {
// `monotag detect`: runs a marker detector on an image, folder, video or recording.
void AddDetectCommand(CLI::App* app);
}  // namespace monotag::cli
