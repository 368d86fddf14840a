#include "config.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <string_view>

#include "config_presets.hpp"
#include "config_schema.hpp"
#include "config_toml.hpp"
#include "grainpile/core/error.hpp"

namespace grainpile::app {

namespace {

using nlohmann::json;

/// Moves the keys of one layer (a preset, a file, one --set, a saved configuration) from
/// their old names to the new ones, and records which were moved.
void renameOldKeys(Node& layer, const std::string& layerName, std::vector<RenamedKey>& renamed) {
  for (const RenamedKey& r : renamedKeys()) {
    const std::vector<std::string> from = splitKey(r.oldKey), to = splitKey(r.newKey);
    if (!layer.isTable() || !layer.table.count(from[0])) continue;
    Node& section = layer.table.at(from[0]);
    if (!section.isTable() || !section.table.count(from[1])) continue;
    if (findIn(layer, r.newKey))
      throw ConfigError(layerName + " sets both " + r.newKey + " and its old name " + r.oldKey);
    Node value = section.table.at(from[1]);
    section.table.erase(from[1]);
    if (section.table.empty()) layer.table.erase(from[0]);
    Node& target = layer.table[to[0]];
    if (!target.isTable()) target = Node::makeTable();
    target.table[to[1]] = value;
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

/// Reads every key of the schema from the merged table, and finds keys it does not know.
class Reader {
 public:
  Reader(const Node& root, bool resolvedInput) : root_(root), resolvedInput_(resolvedInput) {}

  bool has(const std::string& key) const { return findIn(root_, key) != nullptr; }
  /// Set by the user (a file or --set), not by the preset; never for a resolved configuration.
  bool userSet(const std::string& key) const {
    if (resolvedInput_) return false;
    const Node* v = findIn(root_, key);
    return v != nullptr && v->file.rfind("preset ", 0) != 0;
  }

  RunConfig readAll() {
    RunConfig c;
    for (const KeySpec& spec : schema()) {
      const Node* v = findIn(root_, spec.key);
      if (!spec.forModel(c.model.type)) {
        if (v) {
          throw ConfigError(spec.key + " applies to model" + (spec.models.size() > 1 ? "s " : " ") + spec.modelsText() +
                            " only (model.type = \"" + modelName(c.model.type) + "\")");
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
    if (const Node* v = findIn(root_, key)) msg += where(*v);
    const std::string best = suggestKey(key);
    if (!best.empty()) msg += "; did you mean " + best + "?";
    throw ConfigError(msg);
  }

  json resolved = json::object();

 private:
  /// The TOML value as JSON of the key's type, in its range.
  static json convert(const KeySpec& spec, const Node& v) {
    const std::string allowed = spec.allowed().empty() ? "" : " " + spec.allowed();
    auto wrongType = [&](const std::string& what) -> ConfigError {
      return ConfigError(spec.key + " must be " + what + where(v) + " (got " + typeName(v) + ")");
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
        if (v.kind != Node::Kind::Floating && v.kind != Node::Kind::Integer) throw wrongType("a number" + allowed);
        if (v.tooLarge) throw outOfRange(*v.tooLarge + ", past 64 bits");
        const double x = v.kind == Node::Kind::Floating ? v.floating : double(v.integer);
        if (!spec.range.contains(x)) throw outOfRange(number(x));
        return x;
      }
      case KeyType::Integer: {
        if (v.kind != Node::Kind::Integer) throw wrongType("an integer" + allowed);
        if (v.tooLarge) throw outOfRange(*v.tooLarge + ", past 64 bits");
        if (!spec.range.containsInteger(v.integer)) throw outOfRange(std::to_string(v.integer));
        return v.integer;
      }
      case KeyType::Boolean:
        if (v.kind != Node::Kind::Boolean) throw wrongType("true or false");
        return v.boolean;
      case KeyType::String: {
        if (v.kind != Node::Kind::String) throw wrongType(spec.choices.empty() ? "a string" : "one of" + allowed);
        const std::string& s = v.string;
        if (!spec.choices.empty() && std::find(spec.choices.begin(), spec.choices.end(), s) == spec.choices.end())
          throw ConfigError(spec.key + " must be one of" + allowed + where(v) + " (got \"" + s + "\")");
        return s;
      }
      case KeyType::IntList: {
        if (v.kind != Node::Kind::Array) throw wrongType("a list of integers");
        std::vector<int> out;
        for (const Node& e : v.array) {
          if (e.kind != Node::Kind::Integer) throw ConfigError(spec.key + " must be a list of integers" + where(e));
          if (e.tooLarge) throw outOfRange(*e.tooLarge + ", past 64 bits");
          if (!spec.range.containsInteger(e.integer)) throw outOfRange(std::to_string(e.integer));
          out.push_back(int(e.integer));
        }
        if (out.empty() && !spec.emptyListAllowed) throw outOfRange("[]");
        return out;
      }
    }
    throw ConfigError(spec.key + ": unknown type");
  }

  void collect(const Node& v, const std::string& prefix, std::vector<std::string>& unknown) const {
    for (const auto& [k, child] : v.table) {
      const std::string key = prefix.empty() ? k : prefix + "." + k;
      const bool known = findKey(key) != nullptr;
      if (child.isTable() && !known) collect(child, key, unknown);
      else if (!known) unknown.push_back(key);
    }
  }

  const Node& root_;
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
  if (hertzian(c.model.type) && c.model.hertz.tsujiDamping && r.userSet("model.reference_speed"))
    refuse("model.reference_speed", "has no effect with model.tsuji = true (Tsuji damping gives the same restitution at every speed)");
  if (c.protocol.settleTime == 0 && c.protocol.quenchTime == 0 && c.model.settlingDragRate > 0 &&
      r.userSet("model.settling_drag_rate"))
    refuse("model.settling_drag_rate",
           "acts during settling and quenches only, and protocol.settle_time = 0 and protocol.quench_time = 0 turn both off");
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

Node presetTable(const std::string& preset) {
  auto it = presets().find(preset);
  if (it == presets().end()) {
    std::string list;
    for (const auto& n : presetNames()) list += (list.empty() ? "" : ", ") + n;
    throw ConfigError("unknown preset \"" + preset + "\" (presets: " + list + ")");
  }
  return parseText(it->second, "preset " + preset);
}

void applySets(Node& root, const std::vector<std::string>& sets, std::vector<RenamedKey>& renamed) {
  for (const std::string& s : sets) {
    const std::size_t eq = s.find('=');
    if (eq == std::string::npos || eq == 0)
      throw ConfigError("--set expects key=value (got \"" + s + "\")");
    const std::string key = s.substr(0, eq), value = s.substr(eq + 1);
    if (key.front() == '.' || key.back() == '.' || key.find("..") != std::string::npos)
      throw ConfigError("--set: malformed key \"" + key + "\"");
    Node parsed = Node::makeString(value);  // a bare word: a string
    try {
      const Node v = parseText("v = " + value, "--set");
      if (v.table.size() == 1 && v.table.count("v")) parsed = v.table.at("v");
    } catch (const ConfigError&) {
    }
    // Build the nested table for "a.b.c" and merge it.
    Node overlay;
    Node* node = &overlay;
    const std::vector<std::string> parts = splitKey(key);
    for (std::size_t i = 0; i + 1 < parts.size(); ++i) node = &(node->table[parts[i]] = Node::makeTable());
    node->table[parts.back()] = parsed;
    renameOldKeys(overlay, "--set " + key, renamed);
    mergeInto(root, overlay);
  }
}

RunConfig finishConfig(const Node& root, const std::string& preset, const std::optional<std::string>& file,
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
Node fromJson(const json& j, const std::string& key) {
  Node n;
  switch (j.type()) {
    case json::value_t::object:
      for (const auto& [k, v] : j.items()) n.table[k] = fromJson(v, key.empty() ? k : key + "." + k);
      return n;
    case json::value_t::array:
      n.kind = Node::Kind::Array;
      for (const auto& v : j) n.array.push_back(fromJson(v, key));
      return n;
    case json::value_t::string: return Node::makeString(j.get<std::string>());
    case json::value_t::boolean:
      n.kind = Node::Kind::Boolean;
      n.boolean = j.get<bool>();
      return n;
    case json::value_t::number_integer:
      n.kind = Node::Kind::Integer;
      n.integer = j.get<std::int64_t>();
      return n;
    case json::value_t::number_unsigned: {
      const auto u = j.get<std::uint64_t>();
      if (u > std::uint64_t(std::numeric_limits<std::int64_t>::max())) throw ConfigError(key + " is too large");
      n.kind = Node::Kind::Integer;
      n.integer = std::int64_t(u);
      return n;
    }
    case json::value_t::number_float:
      n.kind = Node::Kind::Floating;
      n.floating = j.get<double>();
      return n;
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
  Node root = presetTable(preset);
  std::vector<RenamedKey> renamed;
  Node layer = parseText(text, name);
  renameOldKeys(layer, name, renamed);
  mergeInto(root, layer);
  applySets(root, sets, renamed);
  noteRenamed(renamed, "the configuration");
  return finishConfig(root, preset, name, false, renamed);
}

RunConfig loadConfig(const std::string& preset, const std::optional<std::string>& file,
                     const std::vector<std::string>& sets) {
  Node root = presetTable(preset);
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
    Node layer = parseText(text.str(), *file);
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
  Node saved = fromJson(keys, "");
  std::vector<RenamedKey> renamed;
  renameOldKeys(saved, "the saved configuration", renamed);
  noteRenamed(renamed, "the saved configuration");
  Node root = presetTable(preset);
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
