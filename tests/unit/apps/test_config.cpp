// What the configuration reader decides: the overlay order, the presets, the defaults, the
// messages for bad values and unknown keys, and the old key names.
#include <catch2/catch.hpp>

#include <algorithm>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#define TOML_ENABLE_FORMATTERS 0
#include <toml++/toml.h>

#include "config.hpp"
#include "config_presets.hpp"
#include "config_schema.hpp"
#include "grainpile/core/error.hpp"

using namespace grainpile;
using namespace grainpile::app;
using nlohmann::json;

namespace {

RunConfig load(const std::vector<std::string>& sets, const std::string& preset = "quick", const std::string& file = "") {
  return loadConfigText(preset, file, "test.toml", sets);
}

/// The message loading these overrides throws, or "" if it loads.
std::string errorOf(const std::vector<std::string>& sets, const std::string& file = "") {
  try {
    load(sets, "quick", file);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

/// The value at "a.b" of a resolved configuration.
json at(const json& resolved, const std::string& key) {
  const std::size_t dot = key.find('.');
  if (dot == std::string::npos) return resolved.at(key);
  return resolved.at(key.substr(0, dot)).at(key.substr(dot + 1));
}

/// A JSON value in TOML syntax, for --set.
std::string toToml(const json& v) {
  if (v.is_number_float()) {
    std::ostringstream out;
    out.precision(17);
    out << v.get<double>();
    std::string s = out.str();
    if (s.find_first_of(".e") == std::string::npos) s += ".0";
    return s;
  }
  return v.dump();  // integers, booleans, strings ("..."), lists of integers
}

/// The overrides a key needs to be read and accepted (its model, its integrator, ...).
std::vector<std::string> contextFor(const KeySpec& spec) {
  std::vector<std::string> sets;
  if (!spec.forModel(ModelType::A))
    sets.push_back(std::string("model.type=\"") + modelName(spec.models.back()) + "\"");
  const std::string k = spec.key;
  if (k == "integrator.fixed_step" || k == "integrator.rtol" || k.rfind("integrator.atol", 0) == 0 ||
      k == "integrator.table" || k == "integrator.max_step")
    sets.push_back("integrator.method=\"arkode\"");
  if (k == "observe.path_resolution") sets.push_back("observe.displacement=\"path\"");
  if (k == "base.amplitude") sets.push_back("base.type=\"cosine\"");
  if (k == "integrator.threads") sets.push_back("pile.order=\"x\"");
  return sets;
}

/// Every leaf key of a TOML table, as "a.b".
void leaves(const toml::table& t, const std::string& prefix, std::vector<std::string>& out) {
  for (auto&& [k, child] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (child.is_table()) leaves(*child.as_table(), key, out);
    else out.push_back(key);
  }
}

}  // namespace

TEST_CASE("The layers overlay in order: built-in defaults, preset, file, --set", "[apps]") {
  const RunConfig preset = load({});
  // Not in the preset: the struct's default.
  CHECK(preset.protocol.arrestSpeed == protocol::ProtocolParams{}.arrestSpeed);
  CHECK(preset.pile.velocityAmplitude == PileParams{}.velocityAmplitude);
  // In the preset ("quick": t_max = 0.25), over the default.
  CHECK(preset.protocol.tiltDuration == 0.25);
  CHECK(preset.protocol.tiltDuration != protocol::ProtocolParams{}.tiltDuration);
  const RunConfig file = load({}, "quick", "[protocol]\nt_max = 0.5\n");
  CHECK(file.protocol.tiltDuration == 0.5);
  const RunConfig set = load({"protocol.t_max=0.7"}, "quick", "[protocol]\nt_max = 0.5\n");
  CHECK(set.protocol.tiltDuration == 0.7);
  // Later --set wins over earlier ones.
  CHECK(load({"protocol.t_max=0.7", "protocol.t_max=0.8"}).protocol.tiltDuration == 0.8);
  CHECK(set.resolved.at("preset") == "quick");
  CHECK(set.resolved.at("config_file") == "test.toml");
}

TEST_CASE("Every preset loads and names only keys of the schema, by their current names", "[apps]") {
  REQUIRE(presetNames().size() == presets().size());
  for (const auto& [name, text] : presets()) {
    INFO(name);
    CHECK_NOTHROW(loadConfig(name, std::nullopt, {}));
    std::vector<std::string> keys;
    leaves(toml::parse(std::string_view(text), std::string_view(name)), "", keys);
    for (const std::string& key : keys) {
      INFO(key);
      CHECK(findKey(key) != nullptr);
    }
  }
}

TEST_CASE("Each key not set by a preset reads back as the struct's default", "[apps]") {
  for (const ModelType type : {ModelType::A, ModelType::B}) {
    const std::string preset = type == ModelType::A ? "paper-A" : "paper-B";
    std::vector<std::string> inPreset;
    leaves(toml::parse(std::string_view(presets().at(preset)), std::string_view(preset)), "", inPreset);
    const RunConfig c = loadConfig(preset, std::nullopt, {});
    RunConfig structs;  // default-constructed: the structs' own initialisers
    structs.model.type = type;
    for (const KeySpec& spec : schema()) {
      if (!spec.forModel(type)) {
        const std::string section = spec.key.substr(0, spec.key.find('.'));
        const bool recorded = c.resolved.contains(section) && c.resolved.at(section).contains(spec.key.substr(section.size() + 1));
        CHECK_FALSE(recorded);
        continue;
      }
      if (std::find(inPreset.begin(), inPreset.end(), spec.key) != inPreset.end()) continue;
      INFO(preset << ": " << spec.key);
      CHECK(at(c.resolved, spec.key) == spec.get(c));
      if (spec.key == "observe.bin_width") {
        const double radii = type == ModelType::A ? kBinWidthRadiiModelA : kBinWidthRadiiModelB;
        CHECK(c.binWidth == radii * GrainParams{}.radius);
      } else if (spec.key == "model.eta" && type == ModelType::B) {
        CHECK(c.model.wallEta == 0.0);
      } else {
        CHECK(spec.get(c) == spec.get(structs));
      }
    }
  }
  CHECK(loadConfig("quick", std::nullopt, {}).model.gravity == kStandardGravity);
}

TEST_CASE("Every key round-trips through --set", "[apps]") {
  for (const KeySpec& spec : schema()) {
    INFO(spec.key);
    std::vector<std::string> sets = contextFor(spec);
    const RunConfig base = load(sets);
    const json def = spec.get(base);
    // Its current value, and for numbers one other value in range.
    std::vector<json> values = {def};
    if (spec.type == KeyType::Float) {
      // Zero defaults: a value the other keys' defaults allow.
      const double v = def.get<double>();
      const double fromZero = spec.key == "checkpoint.interval"    ? 0.01
                              : spec.key == "integrator.fixed_step" ? 5e-5
                              : spec.range.hi                       ? 0.5 * *spec.range.hi
                                                                    : 1e-5;
      for (const double other : {v * 1.25, v * 0.8, fromZero})
        if (other != v && spec.range.contains(other)) {
          values.push_back(other);
          break;
        }
      CHECK(values.size() == 2);
    } else if (spec.type == KeyType::Integer) {
      values.push_back(def.get<std::int64_t>() + 1);
    } else if (spec.type == KeyType::Boolean) {
      values.push_back(!def.get<bool>());
    } else if (!spec.choices.empty()) {
      values.push_back(spec.choices.back() == def.get<std::string>() ? spec.choices.front() : spec.choices.back());
    }
    for (const json& value : values) {
      std::vector<std::string> with = sets;
      with.push_back(spec.key + "=" + toToml(value));
      INFO(with.back());
      const RunConfig c = load(with);
      CHECK(spec.get(c) == value);
      CHECK(at(c.resolved, spec.key) == value);
      CHECK_FALSE(c.resolved.contains("deprecated_keys"));
    }
  }
}

TEST_CASE("A value of the wrong type or out of range names the key and what it accepts", "[apps]") {
  CHECK(errorOf({"model.eta=1.5"}) == "model.eta must be in [0, 1] (got 1.5)");
  CHECK(errorOf({"model.eta=\"x\""}) == "model.eta must be a number in [0, 1] (got string)");
  CHECK(errorOf({"observe.roughness_snapshots=1"}) == "observe.roughness_snapshots must be in [2, 1000] (got 1)");
  CHECK(errorOf({"observe.roughness_snapshots=2.5"}) ==
        "observe.roughness_snapshots must be an integer in [2, 1000] (got floating)");
  CHECK(errorOf({"integrator.threads=3"}) == "integrator.threads must be 1 or 2 (got 3)");
  CHECK(errorOf({"output.snapshots=3"}) == "output.snapshots must be true or false (got integer)");
  CHECK(errorOf({"model.type=\"D\""}) == "model.type must be one of A | B | C (got \"D\")");
  CHECK(errorOf({"model.type=1"}) == "model.type must be one of A | B | C (got integer)");
  CHECK(errorOf({"pile.initial_state=1"}) == "pile.initial_state must be a string (got integer)");
  CHECK(errorOf({"pile.layers=[5, 2]"}) == "pile.layers must be at least 1 layer, each in [3, 100000] grains (got 2)");
  CHECK(errorOf({"pile.layers=[]"}) == "pile.layers must be at least 1 layer, each in [3, 100000] grains (got [])");
  CHECK(errorOf({"pile.layers=5"}) == "pile.layers must be a list of integers (got integer)");
  CHECK(errorOf({"integrator.dt=nan"}) == "integrator.dt must be in (0, 0.001] s (got nan)");
  CHECK(errorOf({}, "[model]\neta = 2.0\n") == "model.eta must be in [0, 1] (test.toml line 2) (got 2)");

  // Every number key, just outside its range; every key, a value of another type.
  for (const KeySpec& spec : schema()) {
    INFO(spec.key);
    const std::vector<std::string> context = contextFor(spec);
    if (spec.type == KeyType::Float || spec.type == KeyType::Integer) {
      REQUIRE((spec.range.lo || spec.range.hi));
      const double bad = spec.range.lo ? (spec.range.loOpen ? *spec.range.lo : *spec.range.lo - 1)
                                       : (spec.range.hiOpen ? *spec.range.hi : *spec.range.hi + 1);
      std::vector<std::string> sets = context;
      std::ostringstream value;
      value << bad;
      sets.push_back(spec.key + "=" + (spec.type == KeyType::Float && value.str().find('.') == std::string::npos
                                           ? value.str() + ".0" : value.str()));
      CHECK_THAT(errorOf(sets), Catch::StartsWith(spec.key + " must be " + spec.allowed() + " (got "));
    }
    std::vector<std::string> sets = context;
    sets.push_back(spec.key + (spec.type == KeyType::Boolean ? "=1" : "=true"));
    CHECK_THAT(errorOf(sets), Catch::StartsWith(spec.key + " must be ") &&
                                  (Catch::EndsWith("(got boolean)") || Catch::EndsWith("(got integer)")));
  }
}

TEST_CASE("An unknown key is refused with the closest key of the schema", "[apps]") {
  CHECK(errorOf({"model.etta=0.5"}) == "unknown configuration key model.etta; did you mean model.eta?");
  CHECK(errorOf({"protocol.tilt_mx=20.0"}) == "unknown configuration key protocol.tilt_mx; did you mean protocol.tilt_max?");
  CHECK(errorOf({"observe.roughness_signl=\"eq6\""}) ==
        "unknown configuration key observe.roughness_signl; did you mean observe.roughness_signal?");
  CHECK(errorOf({}, "[zzzz]\nqqqqqqqqqq = 1\n") == "unknown configuration key zzzz.qqqqqqqqqq (test.toml line 2)");
}

TEST_CASE("Old key names are read as the new ones, and recorded", "[apps]") {
  const std::vector<std::pair<std::string, std::string>> oldValues = {
      {"prepare.settle_time", "0.2"},    {"prepare.drag_rate", "50.0"},      {"numerics.neighbour_skin", "0.3"},
      {"numerics.max_overlap", "0.3"},   {"numerics.threads", "2"},          {"events.roughness", "\"eq6\""},
      {"events.filter_time", "0.01"},    {"events.onset_distance", "2.0"},   {"events.onset_quantile", "0.6"}};
  REQUIRE(oldValues.size() == renamedKeys().size());
  for (const RenamedKey& r : renamedKeys()) {
    INFO(r.oldKey);
    REQUIRE(findKey(r.newKey) != nullptr);
    CHECK(findKey(r.oldKey) == nullptr);
    const auto it = std::find_if(oldValues.begin(), oldValues.end(), [&](const auto& p) { return p.first == r.oldKey; });
    REQUIRE(it != oldValues.end());
    const std::vector<std::string> context = {"pile.order=\"x\""};
    std::vector<std::string> withOld = context, withNew = context;
    withOld.push_back(r.oldKey + "=" + it->second);
    withNew.push_back(r.newKey + "=" + it->second);
    const RunConfig oldCfg = load(withOld), newCfg = load(withNew);
    const KeySpec& spec = *findKey(r.newKey);
    CHECK(spec.get(oldCfg) == spec.get(newCfg));
    CHECK(spec.get(oldCfg) != spec.get(load(context)));
    CHECK(oldCfg.resolved.at("deprecated_keys") == json{{r.oldKey, r.newKey}});
    json withoutRecord = oldCfg.resolved;
    withoutRecord.erase("deprecated_keys");
    CHECK(withoutRecord == newCfg.resolved);
    // In one layer both names are refused; across layers the later layer wins.
    const std::string section = r.oldKey.substr(0, r.oldKey.find('.')), name = r.oldKey.substr(r.oldKey.find('.') + 1);
    const std::string newSection = r.newKey.substr(0, r.newKey.find('.')), newName = r.newKey.substr(r.newKey.find('.') + 1);
    const std::string both = "[" + section + "]\n" + name + " = " + it->second + "\n[" + newSection + "]\n" + newName +
                             " = " + it->second + "\n";
    CHECK(errorOf(context, both) == "test.toml sets both " + r.newKey + " and its old name " + r.oldKey);
    const RunConfig later = load({"pile.order=\"x\"", r.newKey + "=" + toToml(spec.get(load(context)))}, "quick",
                                 "[" + section + "]\n" + name + " = " + it->second + "\n");
    CHECK(spec.get(later) == spec.get(load(context)));
  }
}

TEST_CASE("A saved configuration reads back the same, with old or new names", "[apps]") {
  const RunConfig current = load({"integrator.threads=2", "pile.order=\"x\"", "observe.roughness_signal=\"eq6\""});
  CHECK(configFromResolved(current.resolved).resolved == current.resolved);
  // The same run as an earlier version saved it: the renamed keys under their old names.
  json old = current.resolved;
  for (const RenamedKey& r : renamedKeys()) {
    const std::string from = r.newKey.substr(0, r.newKey.find('.')), name = r.newKey.substr(r.newKey.find('.') + 1);
    const std::string to = r.oldKey.substr(0, r.oldKey.find('.')), oldName = r.oldKey.substr(r.oldKey.find('.') + 1);
    old[to][oldName] = old[from][name];
    old[from].erase(name);
  }
  const RunConfig resumed = configFromResolved(old);
  CHECK(resumed.resolved == old);  // kept as saved: the run goes on naming one configuration
  for (const KeySpec& spec : schema())
    if (spec.forModel(ModelType::A)) {
      INFO(spec.key);
      CHECK(spec.get(resumed) == spec.get(current));
    }
  // A configuration that used an old name keeps its record.
  const RunConfig withRecord = load({"numerics.threads=2", "pile.order=\"x\""});
  CHECK(configFromResolved(withRecord.resolved).resolved == withRecord.resolved);
  // The same run, whatever names it was saved with (an ensemble member from an earlier version).
  CHECK(sameConfiguration(old, current.resolved));
  CHECK(sameConfiguration(withRecord.resolved, load({"integrator.threads=2", "pile.order=\"x\""}).resolved));
  CHECK_FALSE(sameConfiguration(withRecord.resolved, current.resolved));
  // An edited one is refused.
  json edited = current.resolved;
  edited["protocol"]["t_max"] = "long";
  CHECK_THROWS_AS(configFromResolved(edited), ConfigError);
}

TEST_CASE("The library's checks name the schema's key for the member it fills", "[apps]") {
  // Set each member out of the schema's range behind the reader's back: the library's own
  // validation must refuse it under the same key.
  const std::vector<std::string> noLibraryCheck = {"seed", "observe.bin_width"};
  for (const KeySpec& spec : schema()) {
    if (spec.type != KeyType::Float && spec.type != KeyType::Integer) continue;
    if (std::find(noLibraryCheck.begin(), noLibraryCheck.end(), spec.key) != noLibraryCheck.end()) continue;
    INFO(spec.key);
    RunConfig c = load(contextFor(spec));
    const double bad = spec.range.lo ? (spec.range.loOpen ? *spec.range.lo : *spec.range.lo - 1)
                                     : (spec.range.hiOpen ? *spec.range.hi : *spec.range.hi + 1);
    spec.set(c, spec.type == KeyType::Float ? json(bad) : json(std::int64_t(bad)));
    auto validateAll = [&c]() {
      c.model.validate();
      c.pile.validate();
      c.protocol.validate();
      c.observe.validate();
      protocol::makeIntegrator(c.integrator);
    };
    CHECK_THROWS_WITH(validateAll(), Catch::StartsWith(spec.key + " must be "));
  }
}

TEST_CASE("Malformed TOML names the file, line and column and shows the line", "[apps]") {
  CHECK(errorOf({}, "[model]\ntype = \"A\"\neta = 0.5.5\n") ==
        "malformed TOML in test.toml line 3 column 10: expected decimal digit or exponent, saw '.' (in a floating-point)\n"
        " 3 | eta = 0.5.5\n"
        "   |          ^");
  CHECK_THAT(errorOf({}, "[model]\neta = 0.5\n[model]\neta = 0.6\n"),
             Catch::StartsWith("malformed TOML in test.toml line 3 column 1: cannot redefine existing table 'model'"));
  // fuzz/seeds/fuzz_config/toml11-literal-string-overflow.toml: toml11 3.7 read past its
  // buffer on it (AddressSanitizer, location::reset from parse_literal_string).
  const std::string finding = "[model]\n'yp\xcf\xcf[''''\xcf\xcf\xcf\xcf";
  CHECK_THAT(errorOf({}, finding), Catch::StartsWith("malformed TOML in test.toml line 2 column "));
}

TEST_CASE("A number past 64 bits names its key, range and line, wherever it is written", "[apps]") {
  CHECK(errorOf({}, "# comment\nseed = 18446744073709551615\n") ==
        "seed must be in [0, 9223372036854775807] (test.toml line 2) (got 18446744073709551615, past 64 bits)");
  CHECK(errorOf({}, "seed = -9_223_372_036_854_775_809\n") ==
        "seed must be in [0, 9223372036854775807] (test.toml line 1) (got -9_223_372_036_854_775_809, past 64 bits)");
  CHECK(errorOf({}, "[pile]\nlayers = [10, 99999999999999999999999 , 8]\n") ==
        "pile.layers must be at least 1 layer, each in [3, 100000] grains (test.toml line 2) (got 99999999999999999999999, past 64 bits)");
  CHECK(errorOf({}, "[model]\neta = 1e400\n") == "model.eta must be in [0, 1] (test.toml line 2) (got 1e400, past 64 bits)");
  // Two on one line, and a key of another type after them: each is read.
  CHECK(errorOf({}, "pile = { layers = [99999999999999999999, 99999999999999999999] }\n") ==
        "pile.layers must be at least 1 layer, each in [3, 100000] grains (test.toml line 1) (got 99999999999999999999, past 64 bits)");
  CHECK(errorOf({"seed=0x1_0000_0000_0000_0000"}) == "seed must be in [0, 9223372036854775807] (got 0x1_0000_0000_0000_0000, past 64 bits)");
  // The largest and smallest 64-bit integers are read exactly.
  CHECK(load({"seed=9223372036854775807"}).seed == 9223372036854775807ULL);
  CHECK(errorOf({"seed=-9223372036854775808"}) == "seed must be in [0, 9223372036854775807] (got -9223372036854775808)");
  // A string that looks like one is a string.
  CHECK(errorOf({}, "seed = \"99999999999999999999\"\n") ==
        "seed must be an integer in [0, 9223372036854775807] (test.toml line 1) (got string)");
}

TEST_CASE("Non-ASCII characters reach toml++ 3.3 only where it reads them safely", "[apps]") {
  // In strings and comments: read.
  CHECK(load({}, "quick", "# d\xc3\xa9j\xc3\xa0 vu\n[pile]\ninitial_state = \"\xcf\xa2.csv\" # \xcf\xa2\n")
            .initialState == "\xcf\xa2.csv");
  CHECK(load({}, "quick", "\xEF\xBB\xBF[protocol]\nt_max = 0.5\n").protocol.tiltDuration == 0.5);  // a byte order mark
  CHECK(load({}, "quick", "[pile]\ninitial_state = '''\n\xcf\xa2'''\n").initialState == "\xcf\xa2");
  // fuzz/seeds/fuzz_config/toml++-nonascii-whitespace.toml: U+03E2 where whitespace may be;
  // toml++ 3.3 reaches __builtin_unreachable there.
  CHECK(errorOf({}, "[pile]\nlayers = [10, \xcf\xa2\n") ==
        "malformed TOML in test.toml line 2 column 15: a non-ASCII character outside a string or comment\n"
        " 2 | layers = [10, \xcf\xa2\n"
        "   |               ^");
  CHECK_THAT(errorOf({}, "a = \"\"\"\\\n\xc2\xa7\"\"\"\n"),  // marzer/tomlplusplus issue 190
             Catch::StartsWith("malformed TOML in test.toml line 2 column 1: toml++ 3.3 cannot read a non-ASCII character"));
  CHECK_THAT(errorOf({}, "a = \"\"\"\\\xc2\xa7\"\"\"\n"),
             Catch::StartsWith("malformed TOML in test.toml line 1 column 9: a non-ASCII character right after a backslash"));
}
