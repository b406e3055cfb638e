#pragma once
// JSON form of a Scene (schema "monotag.scene/1"). Unknown keys are errors that name the
// path of the key, so that a typo never silently falls back to a default.

#include <nlohmann/json_fwd.hpp>

#include "monotag/synth/scene.h"

namespace monotag::synth {

nlohmann::json SceneToJson(const Scene& scene);
Scene SceneFromJson(const nlohmann::json& json);  // throws ConfigError
void ValidateScene(const Scene& scene);           // throws ConfigError

}  // namespace monotag::synth
