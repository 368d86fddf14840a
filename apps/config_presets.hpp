#pragma once
// The built-in presets: TOML overlays on the built-in defaults (keys of config_schema.hpp).
#include <map>
#include <string>

namespace grainpile::app {

/// Preset name -> its TOML text.
const std::map<std::string, std::string>& presets();

}  // namespace grainpile::app
