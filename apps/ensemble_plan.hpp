#pragma once
// The members of an ensemble: every combination of grid points and seeds, each with the
// --set overrides that make its configuration and the directory it is written to.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace grainpile::app {

/// One --grid option: a configuration key and the values it takes (TOML text, as --set).
struct GridAxis {
  std::string key;
  std::vector<std::string> values;
};

/// What `grainpile ensemble` was asked to do (the strings as given).
struct EnsembleSettings {
  std::optional<std::string> configFile;
  std::string preset = "quick";
  std::vector<std::string> sets;     ///< "key=value", applied to every member
  std::vector<GridAxis> grid;        ///< in the order given; the first varies slowest
  std::size_t seeds = 0;             ///< K
  std::uint64_t seed0 = 1;           ///< member seeds seed0, ..., seed0 + K - 1
  std::string out;                   ///< DIR
  std::size_t jobs = 0;              ///< members at once per process; 0: default
  bool retryFailed = false;
  double minDisplacement = 2e-6;     ///< s below this is dropped before a tau fit [m]
  bool plot = false;
  std::string python = "python3";
  bool quiet = false;
  bool allowLarge = false;           ///< --allow-large: members past the run budget (checkBudget)
};

/// The most seeds per grid point (--seeds).
inline constexpr std::int64_t kMaxEnsembleSeeds = 100000;

/// One combination of grid values.
struct GridPoint {
  std::size_t index = 0;
  std::string label;  ///< directory name: "key=value" joined by "__"; "base" without grid
  std::vector<std::pair<std::string, std::string>> values;  ///< (key, value text)
};

/// One run of the ensemble.
struct Member {
  std::size_t index = 0;       ///< gridPoint * seeds + k
  std::size_t gridPoint = 0;
  std::uint64_t seed = 0;
  std::vector<std::string> sets;   ///< settings.sets, then the grid values, then seed
  std::filesystem::path directory; ///< relative to DIR: members/<label>/seed-<seed>
  nlohmann::json resolved;         ///< the configuration loadConfig resolved for it
};

struct EnsemblePlan {
  std::vector<GridPoint> points;
  std::vector<Member> members;
};

/**
 * Parses one --grid option "key=v1,v2,...". Commas inside [...], {...} or quotes do not
 * split (a value may be a TOML list).
 * @throws ConfigError for a missing '=', an empty key or value, or a repeated value
 */
GridAxis parseGridOption(const std::string& text);

/**
 * Builds every member and loads its configuration (loadConfig with the member's sets), so
 * that every configuration error is found before anything runs.
 * @throws ConfigError for K = 0, a repeated grid key, a grid key or seed also given with
 *   --set, a directory label that is not unique, or a member's configuration error (the
 *   message names the grid point)
 */
EnsemblePlan planEnsemble(const EnsembleSettings& settings);

}  // namespace grainpile::app
