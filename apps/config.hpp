#pragma once
// The run configuration: TOML (built-in defaults < preset < file < --set overrides) ->
// validated parameter structs. The only place configuration strings are parsed; the keys,
// their types, ranges and defaults are the schema of config_schema.hpp.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "grainpile/core/params.hpp"
#include "grainpile/protocol/tilt_protocol.hpp"

namespace grainpile::app {

struct OutputParams {
  bool snapshots = true;        ///< extended XYZ at each tilt's end and at the onset
};

struct RunConfig {
  std::string preset;
  std::uint64_t seed = 1;
  ModelParams model;
  PileParams pile;
  std::string initialState;  ///< CSV of a saved state; empty: build the lattice
  protocol::ProtocolParams protocol;
  protocol::ObserveParams observe;
  protocol::IntegratorParams integrator;
  OutputParams output;
  double binWidth = 0.0;     ///< D(s) bin width [m]; its default depends on the model (builtInDefaults)
  /// Every key with the value used, for the outputs; also "preset", "config_file" (if any)
  /// and "deprecated_keys" (old name -> new name, for each old name that was read).
  nlohmann::json resolved;
};

/// Names of the built-in presets.
std::vector<std::string> presetNames();

/**
 * Builds the configuration: the built-in defaults, overlaid by the preset (default "quick"),
 * by the file (if any), and by each "key=value" of sets (value in TOML syntax; bare words
 * are strings). Old key names (renamedKeys()) are read as the new ones, with a note on
 * stderr and in resolved["deprecated_keys"].
 * @throws ConfigError naming the key for unknown keys (with a suggestion), wrong types,
 *   out-of-range values, a missing or malformed file (line and column)
 */
RunConfig loadConfig(const std::string& preset, const std::optional<std::string>& file,
                     const std::vector<std::string>& sets);

/// As loadConfig, with the file's contents given as text (name: for messages).
RunConfig loadConfigText(const std::string& preset, const std::string& text, const std::string& name,
                         const std::vector<std::string>& sets);

/**
 * Rebuilds the configuration from its resolved JSON (RunConfig::resolved, as saved in a run's
 * summary.json or checkpoint): every key of it with the value it had. A configuration saved
 * with old key names is read with the new ones and keeps its own JSON as `resolved`.
 * @throws ConfigError if it does not read back to the same resolved JSON
 */
RunConfig configFromResolved(const nlohmann::json& resolved);

/// Whether two resolved configurations describe the same run: equal once old key names are
/// read as the new ones, whatever their "deprecated_keys" records say.
bool sameConfiguration(const nlohmann::json& a, const nlohmann::json& b);

}  // namespace grainpile::app
