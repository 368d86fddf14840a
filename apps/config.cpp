#include "config.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <mutex>
#include <set>
#include <sstream>
#include <toml.hpp>

#include "config_presets.hpp"
#include "config_schema.hpp"
#include "grainpile/core/error.hpp"

namespace grainpile::app {

namespace {

using nlohmann::json;

std::string where(const toml::value& v) {
  const auto loc = v.location();
  if (loc.line() == 0 || loc.file_name() == "unknown file" || loc.file_name().rfind("preset", 0) == 0 ||
      loc.file_name() == "--set")
    return "";
  return " (" + loc.file_name() + " line " + std::to_string(loc.line()) + ")";
}

void mergeInto(toml::value& base, const toml::value& overlay) {
  for (const auto& [key, value] : overlay.as_table()) {
    auto& table = base.as_table();
    auto it = table.find(key);
    if (it != table.end() && it->second.is_table() && value.is_table()) mergeInto(it->second, value);
    else table[key] = value;
  }
}

/// "malformed TOML in NAME line L column C: <what toml11 says>", then its excerpt.
[[noreturn]] void malformed(const std::string& name, const toml::exception& e) {
  std::string what = e.what();
  // toml11 starts with "[error] toml::<function>: "; the rest of the first line is the cause.
  std::string first = what.substr(0, what.find('\n'));
  const std::string rest = what.find('\n') == std::string::npos ? "" : what.substr(what.find('\n'));
  if (first.rfind("[error] ", 0) == 0) first = first.substr(8);
  if (first.rfind("toml::", 0) == 0 && first.find(": ") != std::string::npos) first = first.substr(first.find(": ") + 2);
  const auto& loc = e.location();
  std::ostringstream out;
  out << "malformed TOML in " << name;
  if (loc.line() > 0) out << " line " << loc.line() << " column " << loc.column();
  out << ": " << first << rest;
  throw ConfigError(out.str());
}

toml::value parseText(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  try {
    return toml::parse(in, name);
  } catch (const toml::exception& e) {
    malformed(name, e);
  } catch (const std::exception& e) {
    throw ConfigError(std::string("malformed TOML in ") + name + ": " + e.what());
  }
}

/// "a.b.c" -> {"a", "b", "c"}.
std::vector<std::string> splitKey(const std::string& key) {
  std::vector<std::string> parts;
  std::size_t pos = 0;
  while (true) {
    const std::size_t dot = key.find('.', pos);
    parts.push_back(key.substr(pos, dot == std::string::npos ? std::string::npos : dot - pos));
    if (dot == std::string::npos) return parts;
    pos = dot + 1;
  }
}

const toml::value* findIn(const toml::value& root, const std::string& key) {
  const toml::value* v = &root;
  for (const std::string& part : splitKey(key)) {
    if (!v->is_table()) return nullptr;
    const auto& t = v->as_table();
    auto it = t.find(part);
    if (it == t.end()) return nullptr;
    v = &it->second;
  }
  return v;
}

/// Moves the keys of one layer (a preset, a file, one --set, a saved configuration) from
/// their old names to the new ones, and records which were moved.
void renameOldKeys(toml::value& layer, const std::string& layerName, std::vector<RenamedKey>& renamed) {
  for (const RenamedKey& r : renamedKeys()) {
    const std::vector<std::string> from = splitKey(r.oldKey), to = splitKey(r.newKey);
    if (!layer.is_table() || !layer.as_table().count(from[0])) continue;
    toml::value& section = layer.as_table().at(from[0]);
    if (!section.is_table() || !section.as_table().count(from[1])) continue;
    if (findIn(layer, r.newKey))
      throw ConfigError(layerName + " sets both " + r.newKey + " and its old name " + r.oldKey);
    toml::value value = section.as_table().at(from[1]);
    section.as_table().erase(from[1]);
    if (section.as_table().empty()) layer.as_table().erase(from[0]);
    toml::value& target = layer.as_table()[to[0]];
    if (!target.is_table()) target = toml::table{};
    target.as_table()[to[1]] = value;
    renamed.push_back(r);
  }
}

/// The same renaming on a resolved configuration (JSON).
json renameOldKeys(json resolved) {
  for (const RenamedKey& r : renamedKeys()) {
    const std::vector<std::string> from = splitKey(r.oldKey), to = splitKey(r.newKey);
    if (!resolved.contains(from[0]) || !resolved[from[0]].is_object() || !resolved[from[0]].contains(from[1])) continue;
    resolved[to[0]][to[1]] = resolved[from[0]][from[1]];
    resolved[from[0]].erase(from[1]);
    if (resolved[from[0]].empty()) resolved.erase(from[0]);
  }
  return resolved;
}

/// One stderr line per old name and process.
void noteRenamed(const std::vector<RenamedKey>& renamed, const std::string& what) {
  static std::mutex mutex;
  static std::set<std::string> noted;
  const std::lock_guard<std::mutex> lock(mutex);
  for (const RenamedKey& r : renamed)
    if (noted.insert(r.oldKey).second)
      std::cerr << "grainpile: note: " << r.oldKey << " (in " << what << ") is the old name of " << r.newKey
                << "; read as " << r.newKey << std::endl;
}

/// The text of a value in its TOML source ("" when it has none, e.g. read from JSON).
std::string sourceText(const toml::value& v) {
  const auto loc = v.location();
  const std::string& line = loc.line_str();
  if (loc.line() == 0 || loc.column() == 0 || line.empty() || loc.column() - 1 + loc.region() > line.size()) return "";
  return line.substr(loc.column() - 1, loc.region());
}

/// toml11 reads an integer past 64 bits as INT64_MAX or INT64_MIN (its stream saturates):
/// the value as written, exactly, or nullopt when it does not fit.
std::optional<std::int64_t> exactInteger(const toml::value& v) {
  const std::int64_t x = v.as_integer();
  if (x != std::numeric_limits<std::int64_t>::max() && x != std::numeric_limits<std::int64_t>::min()) return x;
  const std::string text = sourceText(v);
  if (text.empty()) return x;
  return parseInteger(text);
}

std::string tomlTypeName(const toml::value& v) {
  std::ostringstream out;
  out << v.type();
  return out.str();
}

/// Reads every key of the schema from the merged table, and finds keys it does not know.
class Reader {
 public:
  Reader(const toml::value& root, bool resolvedInput) : root_(root), resolvedInput_(resolvedInput) {}

  bool has(const std::string& key) const { return findIn(root_, key) != nullptr; }
  /// Set by the user (a file or --set), not by the preset; never for a resolved configuration.
  bool userSet(const std::string& key) const {
    if (resolvedInput_) return false;
    const toml::value* v = findIn(root_, key);
    return v != nullptr && v->location().file_name().rfind("preset ", 0) != 0;
  }

  RunConfig readAll() {
    RunConfig c;
    for (const KeySpec& spec : schema()) {
      const toml::value* v = findIn(root_, spec.key);
      if (spec.model && *spec.model != c.model.type) {
        if (v) {
          const bool forA = *spec.model == ModelType::A;
          throw ConfigError(spec.key + " applies to model " + (forA ? "A" : "B") + " only (model.type = \"" +
                            (forA ? "B" : "A") + "\")");
        }
        continue;
      }
      const json value = v ? convert(spec, *v) : spec.get(builtInDefaults(c.model.type, c.model.grain.radius));
      spec.set(c, value);
      read_.push_back(&spec);
    }
    c.pile.seed = c.seed;
    for (const KeySpec* spec : read_) {
      json* node = &resolved;
      const std::vector<std::string> parts = splitKey(spec->key);
      for (std::size_t i = 0; i + 1 < parts.size(); ++i) node = &(*node)[parts[i]];
      (*node)[parts.back()] = spec->get(c);
    }
    return c;
  }

  /// Throws for the first key in the table that the schema does not hold.
  void finish() const {
    std::vector<std::string> unknown;
    collect(root_, "", unknown);
    if (unknown.empty()) return;
    std::sort(unknown.begin(), unknown.end());
    const std::string& key = unknown.front();
    std::string msg = "unknown configuration key " + key;
    if (const toml::value* v = findIn(root_, key)) msg += where(*v);
    const std::string best = suggestKey(key);
    if (!best.empty()) msg += "; did you mean " + best + "?";
    throw ConfigError(msg);
  }

  json resolved = json::object();

 private:
  /// The TOML value as JSON of the key's type, in its range.
  static json convert(const KeySpec& spec, const toml::value& v) {
    const std::string allowed = spec.allowed().empty() ? "" : " " + spec.allowed();
    auto wrongType = [&](const std::string& what) -> ConfigError {
      return ConfigError(spec.key + " must be " + what + where(v) + " (got " + tomlTypeName(v) + ")");
    };
    auto outOfRange = [&](const std::string& got) -> ConfigError {
      return ConfigError(spec.key + " must be " + (spec.allowed().empty() ? "finite" : spec.allowed()) + where(v) +
                         " (got " + got + ")");
    };
    auto number = [](double x) {
      std::ostringstream out;
      out.precision(10);
      out << x;
      return out.str();
    };
    switch (spec.type) {
      case KeyType::Float: {
        if (!v.is_floating() && !v.is_integer()) throw wrongType("a number" + allowed);
        const double x = v.is_floating() ? v.as_floating() : double(v.as_integer());
        if (!spec.range.contains(x)) throw outOfRange(number(x));
        return x;
      }
      case KeyType::Integer: {
        if (!v.is_integer()) throw wrongType("an integer" + allowed);
        const std::optional<std::int64_t> x = exactInteger(v);
        if (!x) throw outOfRange(sourceText(v) + ", past 64 bits");
        if (!spec.range.containsInteger(*x)) throw outOfRange(std::to_string(*x));
        return *x;
      }
      case KeyType::Boolean:
        if (!v.is_boolean()) throw wrongType("true or false");
        return v.as_boolean();
      case KeyType::String: {
        if (!v.is_string()) throw wrongType(spec.choices.empty() ? "a string" : "one of" + allowed);
        const std::string s = v.as_string().str;
        if (!spec.choices.empty() && std::find(spec.choices.begin(), spec.choices.end(), s) == spec.choices.end())
          throw ConfigError(spec.key + " must be one of" + allowed + where(v) + " (got \"" + s + "\")");
        return s;
      }
      case KeyType::IntList: {
        if (!v.is_array()) throw wrongType("a list of integers");
        std::vector<int> out;
        for (const auto& e : v.as_array()) {
          if (!e.is_integer()) throw ConfigError(spec.key + " must be a list of integers" + where(e));
          const std::optional<std::int64_t> x = exactInteger(e);
          if (!x) throw outOfRange(sourceText(e) + ", past 64 bits");
          if (!spec.range.containsInteger(*x)) throw outOfRange(std::to_string(*x));
          out.push_back(int(*x));
        }
        if (out.empty() && !spec.emptyListAllowed) throw outOfRange("[]");
        return out;
      }
    }
    throw ConfigError(spec.key + ": unknown type");
  }

  void collect(const toml::value& v, const std::string& prefix, std::vector<std::string>& unknown) const {
    for (const auto& [k, child] : v.as_table()) {
      const std::string key = prefix.empty() ? k : prefix + "." + k;
      const bool known = findKey(key) != nullptr;
      if (child.is_table() && !known) collect(child, key, unknown);
      else if (!known) unknown.push_back(key);
    }
  }

  const toml::value& root_;
  bool resolvedInput_;
  std::vector<const KeySpec*> read_;
};

/// Refuses keys the user set that the rest of the configuration ignores, and choices that
/// cannot measure anything.
void checkCombinations(const Reader& r, const RunConfig& c) {
  auto refuse = [](const std::string& key, const std::string& why) { throw ConfigError(key + " " + why); };
  if (c.integrator.kind == protocol::IntegratorKind::Verlet) {
    for (const char* k : {"integrator.fixed_step", "integrator.rtol", "integrator.atol_position", "integrator.atol_velocity",
                          "integrator.table", "integrator.max_step"})
      if (r.userSet(k)) refuse(k, "applies to integrator.method = \"arkode\" only (integrator.method is \"verlet\", whose step is integrator.dt)");
  } else {
    if (c.integrator.verlet.threads != 1)
      refuse("integrator.threads", "applies to integrator.method = \"verlet\" only (ARKODE's steps run on one thread)");
    if (r.userSet("integrator.dt"))
      refuse("integrator.dt", "applies to integrator.method = \"verlet\" only (ARKODE's steps follow integrator.rtol, or integrator.fixed_step)");
    if (c.integrator.arkode.fixedStep > 0)
      for (const char* k : {"integrator.rtol", "integrator.atol_position", "integrator.atol_velocity"})
        if (r.userSet(k)) refuse(k, "has no effect with integrator.fixed_step > 0 (the error control is off)");
  }
  if (findKey("observe.displacement")->get(c) == "net" && r.userSet("observe.path_resolution"))
    refuse("observe.path_resolution", "applies to observe.displacement = \"path\" only (it is \"net\")");
  if (c.integrator.verlet.threads == 2 && c.initialState.empty() && !c.pile.orderAlongX)
    refuse("integrator.threads", "= 2 needs pile.order = \"x\": numbered layer by layer, the two threads' grains interleave along every layer and the step runs about 2 times slower than with one thread");
  if (c.model.base.type == BaseType::ImmobileRow && r.userSet("base.amplitude"))
    refuse("base.amplitude", "applies to base.type = \"cosine\" only (it is \"row\")");
  if (c.model.type == ModelType::B && c.model.hertz.tsujiDamping && r.userSet("model.reference_speed"))
    refuse("model.reference_speed", "has no effect with model.tsuji = true (Tsuji damping gives the same restitution at every speed)");
  if (c.protocol.settleTime == 0 && c.model.settlingDragRate > 0 && r.userSet("model.settling_drag_rate"))
    refuse("model.settling_drag_rate", "acts during settling only, and protocol.settle_time = 0 turns settling off");
  if (!c.initialState.empty()) {
    for (const char* k : {"pile.layers", "pile.box_width", "pile.spacing_factor", "pile.displacement_amplitude", "pile.velocity_amplitude",
                          "pile.vacancy_fraction", "pile.size_spread", "pile.order"})
      if (r.userSet(k)) refuse(k, "has no effect with pile.initial_state (the grains come from the file)");
  } else if (!c.pile.layerCounts.empty()) {
    const int longest = *std::max_element(c.pile.layerCounts.begin(), c.pile.layerCounts.end());
    const double width = c.pile.boxWidthSigma > 0 ? c.pile.boxWidthSigma : double(longest);
    if (c.observe.onsetDistance >= width) {
      std::ostringstream why;
      why << "= " << c.observe.onsetDistance << " sigma can never be reached: the box is " << width << " sigma wide";
      refuse("observe.onset_distance", why.str());
    }
  }
  std::ostringstream tMax;
  tMax << c.protocol.tiltDuration;
  if (c.observe.roughnessWindow > c.protocol.tiltDuration)
    refuse("observe.roughness_window", "is longer than protocol.t_max = " + tMax.str() + " s: W of Eq. 6-7 would never be computed");
  if (c.observe.sampleInterval > c.protocol.tiltDuration)
    refuse("observe.sample_interval", "is longer than protocol.t_max = " + tMax.str() + " s: D(s) would never be sampled");
}

toml::value presetTable(const std::string& preset) {
  auto it = presets().find(preset);
  if (it == presets().end()) {
    std::string list;
    for (const auto& n : presetNames()) list += (list.empty() ? "" : ", ") + n;
    throw ConfigError("unknown preset \"" + preset + "\" (presets: " + list + ")");
  }
  return parseText(it->second, "preset " + preset);
}

void applySets(toml::value& root, const std::vector<std::string>& sets, std::vector<RenamedKey>& renamed) {
  for (const std::string& s : sets) {
    const std::size_t eq = s.find('=');
    if (eq == std::string::npos || eq == 0)
      throw ConfigError("--set expects key=value (got \"" + s + "\")");
    const std::string key = s.substr(0, eq), value = s.substr(eq + 1);
    if (key.front() == '.' || key.back() == '.' || key.find("..") != std::string::npos)
      throw ConfigError("--set: malformed key \"" + key + "\"");
    toml::value parsed;
    try {
      std::istringstream in("v = " + value);
      parsed = toml::parse(in, "--set").at("v");
    } catch (const std::exception&) {
      parsed = toml::value(value);  // a bare word: a string
    }
    // Build the nested table for "a.b.c" and merge it.
    toml::value overlay = toml::table{};
    toml::value* node = &overlay;
    const std::vector<std::string> parts = splitKey(key);
    for (std::size_t i = 0; i + 1 < parts.size(); ++i) node = &(node->as_table()[parts[i]] = toml::table{});
    node->as_table()[parts.back()] = parsed;
    renameOldKeys(overlay, "--set " + key, renamed);
    mergeInto(root, overlay);
  }
}

RunConfig finishConfig(const toml::value& root, const std::string& preset, const std::optional<std::string>& file,
                       bool resolvedInput, const std::vector<RenamedKey>& renamed) {
  Reader reader(root, resolvedInput);
  RunConfig c = reader.readAll();
  checkCombinations(reader, c);
  c.model.validate();
  c.pile.validate();
  c.protocol.validate();
  c.observe.validate();
  reader.finish();
  c.preset = preset;
  c.resolved = reader.resolved;
  c.resolved["preset"] = preset;
  if (file) c.resolved["config_file"] = *file;
  if (!renamed.empty()) {
    json& record = c.resolved["deprecated_keys"];
    for (const RenamedKey& r : renamed) record[r.oldKey] = r.newKey;
  }
  return c;
}

/// A JSON value (a resolved configuration) as TOML.
toml::value fromJson(const json& j, const std::string& key) {
  switch (j.type()) {
    case json::value_t::object: {
      toml::value t = toml::table{};
      for (const auto& [k, v] : j.items()) t.as_table()[k] = fromJson(v, key.empty() ? k : key + "." + k);
      return t;
    }
    case json::value_t::array: {
      toml::value a = toml::array{};
      for (const auto& v : j) a.as_array().push_back(fromJson(v, key));
      return a;
    }
    case json::value_t::string: return toml::value(j.get<std::string>());
    case json::value_t::boolean: return toml::value(j.get<bool>());
    case json::value_t::number_integer: return toml::value(j.get<std::int64_t>());
    case json::value_t::number_unsigned: {
      const auto u = j.get<std::uint64_t>();
      if (u > std::uint64_t(std::numeric_limits<std::int64_t>::max())) throw ConfigError(key + " is too large");
      return toml::value(std::int64_t(u));
    }
    case json::value_t::number_float: return toml::value(j.get<double>());
    default: throw ConfigError(key + " has a value TOML cannot hold (" + std::string(j.type_name()) + ")");
  }
}

/// The entries of a resolved configuration that are not keys.
const char* const kResolvedRecords[] = {"preset", "config_file", "deprecated_keys"};

}  // namespace

std::vector<std::string> presetNames() {
  std::vector<std::string> names;
  for (const auto& [name, text] : presets()) names.push_back(name);
  return names;
}

RunConfig loadConfigText(const std::string& preset, const std::string& text, const std::string& name,
                         const std::vector<std::string>& sets) {
  toml::value root = presetTable(preset);
  std::vector<RenamedKey> renamed;
  toml::value layer = parseText(text, name);
  renameOldKeys(layer, name, renamed);
  mergeInto(root, layer);
  applySets(root, sets, renamed);
  noteRenamed(renamed, "the configuration");
  return finishConfig(root, preset, name, false, renamed);
}

RunConfig loadConfig(const std::string& preset, const std::optional<std::string>& file,
                     const std::vector<std::string>& sets) {
  toml::value root = presetTable(preset);
  std::vector<RenamedKey> renamed;
  if (file) {
    if (std::filesystem::is_directory(*file))
      throw ConfigError("configuration file " + *file + " is a directory, not a TOML file");
    if (!std::filesystem::exists(*file)) throw ConfigError("configuration file not found: " + *file);
    if (!std::filesystem::is_regular_file(*file))
      throw ConfigError("configuration file " + *file + " is not a regular file");
    std::ifstream in(*file, std::ios::binary);
    if (!in) throw ConfigError("configuration file cannot be read: " + *file);
    std::ostringstream text;
    text << in.rdbuf();
    toml::value layer = parseText(text.str(), *file);
    renameOldKeys(layer, *file, renamed);
    mergeInto(root, layer);
  }
  applySets(root, sets, renamed);
  noteRenamed(renamed, "the configuration");
  return finishConfig(root, preset, file, false, renamed);
}

RunConfig configFromResolved(const json& resolved) {
  if (!resolved.is_object() || !resolved.contains("preset") || !resolved["preset"].is_string())
    throw ConfigError("the saved configuration has no preset");
  const std::string preset = resolved["preset"].get<std::string>();
  std::optional<std::string> file;
  if (resolved.contains("config_file") && resolved["config_file"].is_string())
    file = resolved["config_file"].get<std::string>();
  json keys = resolved;
  for (const char* record : kResolvedRecords) keys.erase(record);
  toml::value saved = fromJson(keys, "");
  std::vector<RenamedKey> renamed;
  renameOldKeys(saved, "the saved configuration", renamed);
  noteRenamed(renamed, "the saved configuration");
  toml::value root = presetTable(preset);
  mergeInto(root, saved);
  RunConfig c = finishConfig(root, preset, file, true, {});
  if (resolved.contains("deprecated_keys")) c.resolved["deprecated_keys"] = resolved["deprecated_keys"];
  if (c.resolved != renameOldKeys(resolved))
    throw ConfigError("the saved configuration does not read back the same (" + c.resolved.dump() + " vs " +
                      resolved.dump() + ")");
  // A configuration saved with old key names keeps them: the run's summary and checkpoints
  // go on naming one configuration.
  c.resolved = resolved;
  return c;
}

bool sameConfiguration(const json& a, const json& b) {
  if (!a.is_object() || !b.is_object()) return a == b;
  json x = renameOldKeys(a), y = renameOldKeys(b);
  x.erase("deprecated_keys");
  y.erase("deprecated_keys");
  return x == y;
}

}  // namespace grainpile::app
