#include "ensemble_plan.hpp"

#include <algorithm>
#include <set>

#include "config.hpp"
#include "config_schema.hpp"
#include "grainpile/core/error.hpp"

namespace grainpile::app {

namespace {

std::string trim(const std::string& text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string::npos) return "";
  return text.substr(first, text.find_last_not_of(" \t") - first + 1);
}

/// The key of a "key=value" override.
std::string keyOf(const std::string& set) { return trim(set.substr(0, set.find('='))); }

/// A directory-name form of "key=value": characters outside [A-Za-z0-9._=+-] become '_'.
std::string labelPart(const std::string& key, const std::string& value) {
  std::string out = key + "=" + value;
  for (char& c : out) {
    const bool safe = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '.' || c == '_' || c == '=' || c == '+' || c == '-';
    if (!safe) c = '_';
  }
  return out;
}

}  // namespace

GridAxis parseGridOption(const std::string& text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos) throw ConfigError("--grid expects key=v1,v2,... (got \"" + text + "\")");
  GridAxis axis;
  axis.key = trim(text.substr(0, eq));
  if (axis.key.empty()) throw ConfigError("--grid expects key=v1,v2,... (got \"" + text + "\")");
  const std::string list = text.substr(eq + 1);
  int depth = 0;
  char quote = 0;
  std::string value;
  auto finish = [&]() {
    const std::string v = trim(value);
    if (v.empty()) throw ConfigError("--grid " + axis.key + ": empty value in \"" + list + "\"");
    if (std::find(axis.values.begin(), axis.values.end(), v) != axis.values.end())
      throw ConfigError("--grid " + axis.key + ": value " + v + " is given twice");
    axis.values.push_back(v);
    value.clear();
  };
  for (const char c : list) {
    if (quote) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '[' || c == '{') {
      ++depth;
    } else if (c == ']' || c == '}') {
      --depth;
    } else if (c == ',' && depth == 0) {
      finish();
      continue;
    }
    value += c;
  }
  finish();
  return axis;
}

EnsemblePlan planEnsemble(const EnsembleSettings& settings) {
  if (settings.seeds == 0) throw ConfigError("--seeds must be >= 1 (got 0)");
  if (settings.seeds > std::size_t(kMaxEnsembleSeeds))
    throw ConfigError("--seeds must be in [1, " + std::to_string(kMaxEnsembleSeeds) + "] (got " + std::to_string(settings.seeds) + ")");
  if (settings.seed0 > std::uint64_t(kMaxSeed))
    throw ConfigError("--seed0 must be in [0, " + std::to_string(kMaxSeed) + "] (got " + std::to_string(settings.seed0) + ")");
  checkSeedRange(std::int64_t(settings.seed0), std::int64_t(settings.seeds));
  std::set<std::string> setKeys;
  for (const std::string& s : settings.sets) {
    const std::string key = keyOf(s);
    if (key == "seed") throw ConfigError("--set seed=... is not allowed here: member seeds are --seed0 + k, k < --seeds");
    setKeys.insert(key);
  }
  std::set<std::string> gridKeys;
  for (const GridAxis& axis : settings.grid) {
    if (axis.key == "seed") throw ConfigError("--grid seed=... is not allowed: use --seeds and --seed0");
    if (!gridKeys.insert(axis.key).second) throw ConfigError("--grid " + axis.key + " is given twice");
    if (setKeys.count(axis.key))
      throw ConfigError("--grid " + axis.key + " is also given with --set; give it once");
  }

  EnsemblePlan plan;
  // Grid points: the Cartesian product, the first axis varying slowest.
  std::size_t pointCount = 1;
  for (const GridAxis& axis : settings.grid) pointCount *= axis.values.size();
  std::set<std::string> labels;
  for (std::size_t p = 0; p < pointCount; ++p) {
    GridPoint point;
    point.index = p;
    std::size_t rest = p, stride = pointCount;
    for (const GridAxis& axis : settings.grid) {
      stride /= axis.values.size();
      const std::string& value = axis.values[rest / stride];
      rest %= stride;
      point.values.emplace_back(axis.key, value);
      point.label += (point.label.empty() ? "" : "__") + labelPart(axis.key, value);
    }
    if (point.label.empty()) point.label = "base";
    if (point.label.size() > 200)
      throw ConfigError("grid point " + point.label.substr(0, 60) + "...: directory label longer than 200 characters");
    if (!labels.insert(point.label).second)
      throw ConfigError("two grid points have the same directory label " + point.label +
                        " (values differing only in characters outside [A-Za-z0-9._=+-])");
    plan.points.push_back(point);
  }

  for (const GridPoint& point : plan.points) {
    for (std::size_t k = 0; k < settings.seeds; ++k) {
      Member m;
      m.index = plan.members.size();
      m.gridPoint = point.index;
      m.seed = settings.seed0 + k;
      m.sets = settings.sets;
      for (const auto& [key, value] : point.values) m.sets.push_back(key + "=" + value);
      m.sets.push_back("seed=" + std::to_string(m.seed));
      m.directory = std::filesystem::path("members") / point.label / ("seed-" + std::to_string(m.seed));
      try {
        const RunConfig config = loadConfig(settings.preset, settings.configFile, m.sets);
        if (!settings.allowLarge) checkBudget(config, "--allow-large");
        m.resolved = config.resolved;
      } catch (const ConfigError& e) {
        throw ConfigError(std::string(e.what()) +
                          (point.values.empty() ? "" : " (at grid point " + point.label + ")"));
      }
      plan.members.push_back(std::move(m));
    }
  }
  return plan;
}

}  // namespace grainpile::app
