#pragma once
/**
 * The configuration schema: every key of a run's TOML configuration with its type, unit,
 * allowed range, help text and the RunConfig member it fills. The reader (config.cpp), its
 * range and type messages, `grainpile keys` (docs/keys.md) and the "did you mean"
 * suggestions all read this one table.
 *
 * Defaults are not written in the table: a key's default is its member in a
 * default-constructed RunConfig (the structs' own initialisers), except the two that depend
 * on the model, which builtInDefaults() sets: model.eta (0 for model B; the struct holds
 * model A's) and observe.bin_width (kBinWidthRadiiModelA/B grain radii).
 *
 * Each section names the component it configures: [model] (with [grain] and [base]) the
 * System's ModelParams, [pile] the PileParams, [protocol] the ProtocolParams, [observe] the
 * ObserveParams and the D(s) binning, [integrator] the IntegratorParams and the step's
 * threads, [output] and [checkpoint] what the run writes. Keys renamed to make the sections
 * match are listed by renamedKeys(); their old names are still read, with a note.
 */
#include <cstdint>
#include <algorithm>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "config.hpp"

namespace grainpile::app {

enum class KeyType { Float, Integer, Boolean, String, IntList };

/// "float", "integer", "boolean", "string", "list of integers".
std::string typeName(KeyType type);

/// An interval of allowed numbers (for a list: of each element). Unset bounds are open-ended.
struct Range {
  std::optional<double> lo, hi;
  bool loOpen = false, hiOpen = false;
  /// Exact bounds of an integer key (lo and hi hold them as doubles too, rounded).
  std::optional<std::int64_t> intLo, intHi;
  /// Finite (for floats) and inside the bounds.
  bool contains(double value) const;
  /// Inside the exact integer bounds (or, without them, the double bounds).
  bool containsInteger(std::int64_t value) const;
  /// "in [0, 1]", "> 0", ">= 3", or "" when unbounded.
  std::string text() const;
};

/// One key of the configuration.
struct KeySpec {
  std::string key;   ///< "section.name" (or "seed")
  KeyType type = KeyType::Float;
  std::string unit;  ///< SI unit, a scale such as "sigma", or "" when dimensionless
  Range range;       ///< numbers: checked when the key is read
  /// Replaces range.text() + unit in messages and docs when a bound is another key (the
  /// library checks that bound, e.g. "in [0, protocol.t_max] s").
  std::string rangeNote;
  std::vector<std::string> choices;  ///< strings: the allowed words (empty: any text)
  std::vector<ModelType> models;     ///< read for these model types only (empty: every one)
  bool emptyListAllowed = false;     ///< IntList: [] is a value (else refused)
  std::string help;
  std::function<nlohmann::json(const RunConfig&)> get;            ///< the member's value
  std::function<void(RunConfig&, const nlohmann::json&)> set;     ///< value of type `type`

  /// Whether the key is read for model type t.
  bool forModel(ModelType t) const {
    return models.empty() || std::find(models.begin(), models.end(), t) != models.end();
  }
  /// "A", "B and C", ...: the models of a model-specific key.
  std::string modelsText() const;

  /// What the key accepts, as messages and docs print it: "in [0, 1]", "> 0 s",
  /// "A | B", "" (any value of the type).
  std::string allowed() const;
};

/// A key whose name changed; the old name is still read (with a deprecation note).
struct RenamedKey {
  std::string oldKey, newKey;
};

/// Every key, in reading order: a key's default may depend only on keys before it.
const std::vector<KeySpec>& schema();

/// The key's entry, or nullptr.
const KeySpec* findKey(const std::string& key);

/// The old names still accepted.
const std::vector<RenamedKey>& renamedKeys();

/// The key of the schema closest to an unknown one, or "" when none is close.
std::string suggestKey(const std::string& unknown);

/// The built-in defaults for this model type and grain radius [m]: a default-constructed
/// RunConfig with the model-dependent defaults set.
RunConfig builtInDefaults(ModelType type, double grainRadius);

/// A key's built-in default for the given model type (grain radius: its default), as JSON.
nlohmann::json builtInDefault(const KeySpec& spec, ModelType type);

/// The largest seed: seeds are 63-bit, in [0, kMaxSeed] (an ensemble's seeds too).
inline constexpr std::int64_t kMaxSeed = INT64_MAX;

/// An integer as TOML writes it (decimal with an optional sign, 0x / 0o / 0b, '_' between
/// digits) or as a command-line option gives it (decimal), exactly: nullopt when the text is
/// not an integer or does not fit in 64 signed bits (nothing wraps, nothing is capped).
std::optional<std::int64_t> parseInteger(const std::string& text);

/// A command-line option's integer in [lo, hi]; else ConfigError "OPTION must be an integer
/// in [lo, hi] (got TEXT)".
std::int64_t integerOption(const std::string& option, const std::string& text, std::int64_t lo, std::int64_t hi);

/// The seeds first, ..., first + count - 1 (ensemble members): count >= 1 and the last seed
/// <= kMaxSeed, checked without overflow; else ConfigError naming --seed0 and --seeds.
void checkSeedRange(std::int64_t first, std::int64_t count);

/// What a run would hold or write, against the budget a run may use without --allow-large.
struct BudgetItem {
  std::string what;     ///< "grains", "tilts", ...
  std::string formula;  ///< how it follows from the keys, e.g. "protocol.t_max / protocol.check_interval"
  std::string keys;     ///< the keys to change
  double value = 0;
  double limit = 0;
};

/// The run's size against the budgets (grains, tilts, energy rows per tilt, D(s) samples
/// per tilt x surface grains).
std::vector<BudgetItem> runBudget(const RunConfig& config);

/// ConfigError for the first budget the configuration exceeds, naming the keys and the
/// flag that allows it (`allowFlag`, e.g. "--allow-large").
void checkBudget(const RunConfig& config, const std::string& allowFlag);

/// A JSON value as the docs and messages print it (numbers with 6 significant digits).
std::string formatValue(const nlohmann::json& value);

}  // namespace grainpile::app
