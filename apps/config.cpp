#include "config.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <toml.hpp>

#include "grainpile/core/error.hpp"

namespace grainpile::app {

namespace {

// Presets: TOML overlays on the built-in defaults.
const std::map<std::string, std::string>& presets() {
  static const std::map<std::string, std::string> table = {
      {"paper-A", R"(
[model]
type = "A"
eta = 0.95
[integrator]
method = "verlet"
dt = 1e-7
)"},
      {"paper-A-eta0.5", R"(
[model]
type = "A"
eta = 0.5
[integrator]
method = "verlet"
dt = 1e-7
)"},
      {"paper-B", R"(
[model]
type = "B"
restitution = 0.75
[integrator]
method = "verlet"
dt = 1e-7
)"},
      {"quick", R"(
[model]
type = "A"
eta = 0.95
[pile]
layers = [40, 39, 40, 39]
spacing_factor = 1.02
displacement_amplitude = 1.5e-5
[prepare]
drag_rate = 100.0
settle_time = 0.3
[protocol]
tilt_start = 10.0
tilt_step = 2.0
tilt_max = 40.0
t_max = 0.25
post_onset_time = 0.05
[integrator]
method = "verlet"
dt = 2e-6
)"},
  };
  return table;
}

std::size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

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

/// Reads typed keys from the merged table, records docs and resolved values, and finds
/// keys nobody asked for.
class Reader {
 public:
  Reader(const toml::value& root, std::vector<KeyDoc>* docs) : root_(root), docs_(docs) {}

  const toml::value* find(const std::string& key) const {
    const toml::value* v = &root_;
    std::size_t pos = 0;
    while (true) {
      const std::size_t dot = key.find('.', pos);
      const std::string part = key.substr(pos, dot == std::string::npos ? std::string::npos : dot - pos);
      if (!v->is_table()) return nullptr;
      const auto& t = v->as_table();
      auto it = t.find(part);
      if (it == t.end()) return nullptr;
      v = &it->second;
      if (dot == std::string::npos) return v;
      pos = dot + 1;
    }
  }
  bool has(const std::string& key) const { return find(key) != nullptr; }
  /// Set by the user (a file or --set), not by the preset; never for a resolved configuration.
  bool userSet(const std::string& key) const {
    if (resolvedInput) return false;
    const toml::value* v = find(key);
    return v != nullptr && v->location().file_name().rfind("preset ", 0) != 0;
  }
  bool resolvedInput = false;  ///< reading a configuration that was valid when it was resolved

  double number(const std::string& key, double def, const std::string& unit, const std::string& doc) {
    note(key, "float", toString(def), unit, doc);
    double out = def;
    if (const toml::value* v = find(key)) {
      if (v->is_floating()) out = v->as_floating();
      else if (v->is_integer()) out = double(v->as_integer());
      else throw ConfigError(key + " must be a number" + where(*v) + " (got " + typeName(*v) + ")");
    }
    setResolved(key, out);
    return out;
  }
  long integer(const std::string& key, long def, const std::string& unit, const std::string& doc) {
    note(key, "integer", std::to_string(def), unit, doc);
    long out = def;
    if (const toml::value* v = find(key)) {
      if (!v->is_integer()) throw ConfigError(key + " must be an integer" + where(*v) + " (got " + typeName(*v) + ")");
      out = long(v->as_integer());
    }
    setResolved(key, out);
    return out;
  }
  bool boolean(const std::string& key, bool def, const std::string& doc) {
    note(key, "boolean", def ? "true" : "false", "", doc);
    bool out = def;
    if (const toml::value* v = find(key)) {
      if (!v->is_boolean()) throw ConfigError(key + " must be true or false" + where(*v) + " (got " + typeName(*v) + ")");
      out = v->as_boolean();
    }
    setResolved(key, out);
    return out;
  }
  std::string choice(const std::string& key, const std::string& def, const std::vector<std::string>& allowed,
                     const std::string& doc) {
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : " | ") + a;
    note(key, "string", "\"" + def + "\"", list, doc);
    std::string out = def;
    if (const toml::value* v = find(key)) {
      if (!v->is_string()) throw ConfigError(key + " must be a string" + where(*v) + " (got " + typeName(*v) + ")");
      out = v->as_string().str;
    }
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), out) == allowed.end())
      throw ConfigError(key + " must be one of " + list + " (got \"" + out + "\")");
    setResolved(key, out);
    return out;
  }
  std::string text(const std::string& key, const std::string& def, const std::string& doc) {
    return choice(key, def, {}, doc);
  }
  std::vector<int> intList(const std::string& key, const std::vector<int>& def, const std::string& doc) {
    std::string d = "[";
    for (std::size_t i = 0; i < def.size(); ++i) d += (i ? ", " : "") + std::to_string(def[i]);
    note(key, "list of integers", d + "]", "grains", doc);
    std::vector<int> out = def;
    if (const toml::value* v = find(key)) {
      if (!v->is_array()) throw ConfigError(key + " must be a list of integers" + where(*v) + " (got " + typeName(*v) + ")");
      out.clear();
      for (const auto& e : v->as_array()) {
        if (!e.is_integer()) throw ConfigError(key + " must be a list of integers" + where(e));
        out.push_back(int(e.as_integer()));
      }
    }
    setResolved(key, out);
    return out;
  }

  /// Throws for the first key in the table that no reader asked for.
  void finish() const {
    std::vector<std::string> unknown;
    collect(root_, "", unknown);
    if (unknown.empty()) return;
    const std::string& key = unknown.front();
    std::string best;
    std::size_t bestDistance = 1000;
    for (const auto& k : known_) {
      const std::size_t d = editDistance(key, k);
      if (d < bestDistance) bestDistance = d, best = k;
    }
    std::string msg = "unknown configuration key " + key;
    if (const toml::value* v = find(key)) msg += where(*v);
    if (bestDistance <= std::max<std::size_t>(3, key.size() / 3)) msg += "; did you mean " + best + "?";
    throw ConfigError(msg);
  }

  nlohmann::json resolved = nlohmann::json::object();

 private:
  static std::string typeName(const toml::value& v) {
    std::ostringstream out;
    out << v.type();
    return out.str();
  }
  static std::string toString(double v) {
    std::ostringstream out;
    out << v;
    return out.str();
  }
  void note(const std::string& key, const std::string& type, const std::string& def,
            const std::string& unit, const std::string& doc) {
    known_.insert(key);
    if (docs_) docs_->push_back({key, type, def, unit, doc});
  }
  template <class T>
  void setResolved(const std::string& key, const T& value) {
    nlohmann::json* node = &resolved;
    std::size_t pos = 0;
    while (true) {
      const std::size_t dot = key.find('.', pos);
      if (dot == std::string::npos) {
        (*node)[key.substr(pos)] = value;
        return;
      }
      node = &(*node)[key.substr(pos, dot - pos)];
      pos = dot + 1;
    }
  }
  void collect(const toml::value& v, const std::string& prefix, std::vector<std::string>& unknown) const {
    for (const auto& [k, child] : v.as_table()) {
      const std::string key = prefix.empty() ? k : prefix + "." + k;
      if (child.is_table() && !known_.count(key)) collect(child, key, unknown);
      else if (!known_.count(key)) unknown.push_back(key);
    }
    std::sort(unknown.begin(), unknown.end());
  }

  const toml::value& root_;
  std::vector<KeyDoc>* docs_;
  std::set<std::string> known_;
};

/// Refuses keys the user set that the rest of the configuration ignores, and choices that
/// cannot measure anything.
void checkCombinations(const Reader& r, const RunConfig& c, const std::string& method, const std::string& disp,
                       const std::string& base) {
  auto refuse = [](const std::string& key, const std::string& why) { throw ConfigError(key + " " + why); };
  if (method == "verlet") {
    for (const char* k : {"integrator.fixed_step", "integrator.rtol", "integrator.atol_position", "integrator.atol_velocity",
                          "integrator.table", "integrator.max_step"})
      if (r.userSet(k)) refuse(k, "applies to integrator.method = \"arkode\" only (integrator.method is \"verlet\", whose step is integrator.dt)");
  } else {
    if (c.model.threads != 1)
      refuse("numerics.threads", "applies to integrator.method = \"verlet\" only (ARKODE's steps run on one thread)");
    if (r.userSet("integrator.dt"))
      refuse("integrator.dt", "applies to integrator.method = \"verlet\" only (ARKODE's steps follow integrator.rtol, or integrator.fixed_step)");
    if (c.integrator.arkode.fixedStep > 0)
      for (const char* k : {"integrator.rtol", "integrator.atol_position", "integrator.atol_velocity"})
        if (r.userSet(k)) refuse(k, "has no effect with integrator.fixed_step > 0 (the error control is off)");
  }
  if (disp == "net" && r.userSet("observe.path_resolution"))
    refuse("observe.path_resolution", "applies to observe.displacement = \"path\" only (it is \"net\")");
  if (c.model.threads == 2 && c.initialState.empty() && !c.pile.orderAlongX)
    refuse("numerics.threads", "= 2 needs pile.order = \"x\": numbered layer by layer, the two threads' grains interleave along every layer and the step runs about 2 times slower than with one thread");
  if (base == "row" && r.userSet("base.amplitude"))
    refuse("base.amplitude", "applies to base.type = \"cosine\" only (it is \"row\")");
  if (c.model.type == ModelType::B && c.model.hertz.tsujiDamping && r.userSet("model.reference_speed"))
    refuse("model.reference_speed", "has no effect with model.tsuji = true (Tsuji damping gives the same restitution at every speed)");
  if (c.protocol.settleTime == 0 && c.model.settlingDragRate > 0 && r.userSet("prepare.drag_rate"))
    refuse("prepare.drag_rate", "acts during settling only, and prepare.settle_time = 0 turns settling off");
  if (!c.initialState.empty()) {
    for (const char* k : {"pile.layers", "pile.spacing_factor", "pile.displacement_amplitude", "pile.velocity_amplitude",
                          "pile.vacancy_fraction", "pile.size_spread", "pile.order"})
      if (r.userSet(k)) refuse(k, "has no effect with pile.initial_state (the grains come from the file)");
  } else if (!c.pile.layerCounts.empty()) {
    const int longest = *std::max_element(c.pile.layerCounts.begin(), c.pile.layerCounts.end());
    if (c.observe.onsetDistance >= double(longest)) {
      std::ostringstream why;
      why << "= " << c.observe.onsetDistance << " sigma can never be reached: the pile is " << longest << " grains long";
      refuse("events.onset_distance", why.str());
    }
  }
  std::ostringstream tMax;
  tMax << c.protocol.tiltDuration;
  if (c.observe.roughnessWindow > c.protocol.tiltDuration)
    refuse("observe.roughness_window", "is longer than protocol.t_max = " + tMax.str() + " s: W of Eq. 6-7 would never be computed");
  if (c.observe.sampleInterval > c.protocol.tiltDuration)
    refuse("observe.sample_interval", "is longer than protocol.t_max = " + tMax.str() + " s: D(s) would never be sampled");
}

/// Reads every key into a RunConfig (the one place the schema is written down).
RunConfig readAll(Reader& r) {
  RunConfig c;
  c.seed = std::uint64_t(r.integer("seed", 1, "", "seeds every random choice (preparation); same seed, same numbers"));
  if (long(c.seed) < 0) throw ConfigError("seed must be >= 0");

  // Model.
  const std::string type = r.choice("model.type", "A", {"A", "B"}, "A: exp-6 repulsion, dissipation at the walls; B: Hertz contact with restitution");
  c.model.type = type == "A" ? ModelType::A : ModelType::B;
  c.model.grain.radius = r.number("grain.radius", 1e-3, "m", "disk radius r (sigma = 2 r)");
  c.model.grain.mass = r.number("grain.mass", 4.4e-4, "kg", "disk mass m");
  c.model.gravity = r.number("model.gravity", 9.81, "m/s^2", "g");
  c.model.wallEta = r.number("model.eta", c.model.type == ModelType::A ? 0.95 : 0.0, "in [0, 1]",
                             "fraction of the normal kinetic energy lost in a side-wall collision (default 0.95 for A, 0 for B)");
  if (c.model.type == ModelType::A) {
    for (const char* k : {"model.normal_stiffness", "model.restitution", "model.reference_speed", "model.tsuji"})
      if (r.has(k)) throw ConfigError(std::string(k) + " applies to model B only (model.type = \"A\")");
  } else {
    for (const char* k : {"model.epsilon", "model.alpha"})
      if (r.has(k)) throw ConfigError(std::string(k) + " applies to model A only (model.type = \"B\")");
  }
  if (c.model.type == ModelType::A) {
    c.model.exp6.epsilon = r.number("model.epsilon", 2.9697e-4, "J", "model A: exp-6 energy scale eps");
    c.model.exp6.alpha = r.number("model.alpha", 55, "> 6", "model A: exp-6 steepness alpha");
  } else {
    c.model.hertz.normalStiffness = r.number("model.normal_stiffness", 1e6, "N/m^1.5", "model B: Hertz k_n");
    c.model.hertz.restitution = r.number("model.restitution", 0.75, "in (0, 1]", "model B: restitution e of a head-on collision at the reference speed (1: no damping)");
    c.model.hertz.referenceSpeed = r.number("model.reference_speed", 0.0, "m/s", "model B: relative normal speed of the calibration collision; 0 means sqrt(g sigma)");
    c.model.hertz.tsujiDamping = r.boolean("model.tsuji", false, "model B: Tsuji-type damping ~ delta^(1/4) (e independent of speed, force continuous at contact)");
  }
  const std::string base = r.choice("base.type", "row", {"row", "cosine"}, "corrugation: immobile row of virtual grains, or analytic V0 (1 - cos(2 pi x / sigma)) with a floor");
  c.model.base.type = base == "row" ? BaseType::ImmobileRow : BaseType::Cosine;
  c.model.base.cosineAmplitude = r.number("base.amplitude", 5.8e-7, "J", "V0 of the cosine base (default: same barrier as the immobile row)");
  c.model.settlingDragRate = r.number("prepare.drag_rate", 0.0, "1/s", "global viscous drag during settling only (e.g. 100 for disordered model A piles)");
  c.model.neighbourSkin = r.number("numerics.neighbour_skin", 0.2, "sigma", "neighbour-list skin");
  c.model.maxOverlapFraction = r.number("numerics.max_overlap", 0.2, "sigma", "a pair overlap beyond this stops the run as a blow-up");
  c.model.threads = int(r.integer("numerics.threads", 1, "", "threads of a Verlet step, 1 or 2 (bitwise the same results; 2 keep the second core busy while a run steps)"));

  // Pile.
  c.pile.layerCounts = r.intList("pile.layers", {300, 298, 300, 298}, "grains per layer, from the bottom (the paper's 298/300/298/300 from the surface)");
  c.pile.spacingFactor = r.number("pile.spacing_factor", 1.0, "in [1, 2]", "lattice spacing / sigma (> 1: grains start apart and settle)");
  c.pile.displacementAmplitude = r.number("pile.displacement_amplitude", 0.0, "m", "uniform random displacement per axis");
  c.pile.velocityAmplitude = r.number("pile.velocity_amplitude", 0.0, "m/s", "uniform random velocity per axis");
  c.pile.vacancyFraction = r.number("pile.vacancy_fraction", 0.0, "in [0, 0.5]", "fraction of grains removed at random");
  c.pile.sizeSpread = r.number("pile.size_spread", 0.0, "in [0, 0.2]", "radii uniform in r (1 +- spread)");
  c.pile.maxInitialOverlap = r.number("pile.max_initial_overlap", 0.01, "contact distance", "largest overlap allowed in the prepared state");
  c.pile.orderAlongX = r.choice("pile.order", "layers", {"layers", "x"}, "grain numbering: layer by layer, or along x across the layers (what numerics.threads = 2 needs); the same pile, other last bits") == "x";
  c.initialState = r.text("pile.initial_state", "", "CSV of positions and velocities (as written in state_*.csv) instead of the lattice; relative paths from the working directory");
  c.pile.seed = c.seed;

  // Protocol.
  c.protocol.settleTime = r.number("prepare.settle_time", 0.5, "s", "longest settling stage before the first tilt (0: none)");
  c.protocol.tiltStartDeg = r.number("protocol.tilt_start", 0.0, "deg", "Theta_0: tilt of the settling stage");
  c.protocol.tiltStepDeg = r.number("protocol.tilt_step", 1.0, "deg", "tilt increment");
  c.protocol.tiltMaxDeg = r.number("protocol.tilt_max", 40.0, "deg", "last tilt tried");
  c.protocol.tiltDuration = r.number("protocol.t_max", 1.0, "s", "longest evolution at one tilt");
  c.protocol.minTiltDuration = r.number("protocol.min_time", 0.05, "s", "no arrest test before this time in a tilt");
  c.protocol.arrestSpeed = r.number("protocol.arrest_speed", 1e-4, "m/s", "motion is arrested when KE < (1/2) sum m v^2 at this speed");
  c.protocol.postOnsetTime = r.number("protocol.post_onset_time", 0.1, "s", "evolution after the layer-sliding onset");
  c.protocol.checkInterval = r.number("protocol.check_interval", 1e-3, "s", "interval of arrest checks, energy rows and progress");

  // Observables and events.
  c.observe.sampleInterval = r.number("observe.sample_interval", 0.0125, "s", "D(s) sample grid (the paper's tau0)");
  const std::string disp = r.choice("observe.displacement", "net", {"net", "path"}, "s: net displacement |r(t) - r(t0)| or path length");
  c.observe.displacement = disp == "net" ? observe::DisplacementMode::Net : observe::DisplacementMode::PathLength;
  c.observe.pathResolution = r.number("observe.path_resolution", 0.0, "s", "path-length sampling interval (0: the sample grid)");
  const std::string surf = r.choice("observe.surface", "auto", {"auto", "lattice", "geometric"}, "surface rule: lattice top row, geometric (uncovered grains), auto = lattice for the perfect lattice");
  c.observe.surface = surf == "auto" ? std::optional<observe::SurfaceRule>() : surf == "lattice" ? observe::SurfaceRule::Lattice : observe::SurfaceRule::Geometric;
  c.observe.roughnessWindow = r.number("observe.roughness_window", 0.0125, "s", "Delta of Eq. 6-7");
  c.observe.roughnessSnapshots = int(r.integer("observe.roughness_snapshots", 10, "", "snapshots per window in Eq. 6-7"));
  const std::string sig = r.choice("events.roughness", "top_layer", {"top_layer", "eq6"}, "signal of the t_W detector: top-layer width, or one-snapshot Eq. 6");
  c.observe.roughnessSignal = sig == "top_layer" ? protocol::RoughnessSignal::SurfaceWidth : protocol::RoughnessSignal::Eq6;
  c.observe.filterTime = r.number("events.filter_time", 0.005, "s", "time constant of the filtered roughness");
  c.observe.onsetDistance = r.number("events.onset_distance", 1.0, "sigma", "onset: downslope displacement to pass");
  c.observe.onsetQuantile = r.number("events.onset_quantile", 0.5, "in (0, 1)", "onset: fraction of surface grains that must pass it (0.5: the median)");
  const double defaultBin = (c.model.type == ModelType::A ? 1.6 : 2.0) * c.model.grain.radius;
  c.binWidth = r.number("observe.bin_width", defaultBin, "m", "D(s) bin width (default 1.6 r for A, 2 r for B)");
  requireParam(std::isfinite(c.binWidth) && c.binWidth > 0, "observe.bin_width", c.binWidth, "> 0 m");

  // Integrator.
  const std::string method = r.choice("integrator.method", "verlet", {"verlet", "arkode"}, "fixed-step velocity Verlet or ARKODE explicit RK with error control");
  c.integrator.kind = method == "verlet" ? protocol::IntegratorKind::Verlet : protocol::IntegratorKind::Arkode;
  c.integrator.verlet.timeStep = r.number("integrator.dt", 1e-7, "s", "Verlet step");
  c.integrator.arkode.table = r.text("integrator.table", "DORMAND_PRINCE_7_4_5", "ARKODE Butcher table (e.g. BOGACKI_SHAMPINE_4_2_3, VERNER_8_5_6, FEHLBERG_13_7_8)");
  c.integrator.arkode.relativeTolerance = r.number("integrator.rtol", 1e-6, "", "ARKODE relative tolerance");
  c.integrator.arkode.absoluteTolerancePosition = r.number("integrator.atol_position", 1e-9, "m", "ARKODE absolute tolerance of positions");
  c.integrator.arkode.absoluteToleranceVelocity = r.number("integrator.atol_velocity", 1e-6, "m/s", "ARKODE absolute tolerance of velocities");
  c.integrator.arkode.maxStep = r.number("integrator.max_step", 1e-4, "s", "ARKODE largest step (a tenth of the shortest contact time)");
  c.integrator.arkode.fixedStep = r.number("integrator.fixed_step", 0.0, "s", "ARKODE fixed step without error control (0: adaptive); for convergence studies");
  requireParam(std::isfinite(c.integrator.verlet.timeStep) && c.integrator.verlet.timeStep > 0 &&
                   c.integrator.verlet.timeStep <= 1e-3,
               "integrator.dt", c.integrator.verlet.timeStep, "in (0, 1e-3] s");

  c.output.snapshots = r.boolean("output.snapshots", true, "write extended-XYZ snapshots at each tilt's end and at the onset");
  c.protocol.checkpointInterval = r.number("checkpoint.interval", 0.0, "s", "checkpoints inside a stage every this much simulated time, a whole multiple of protocol.check_interval (0: at the end of settling and of every tilt only)");

  checkCombinations(r, c, method, disp, base);

  c.model.validate();
  c.pile.validate();
  c.protocol.validate();
  c.observe.validate();
  return c;
}

}  // namespace

std::vector<std::string> presetNames() {
  std::vector<std::string> names;
  for (const auto& [name, text] : presets()) names.push_back(name);
  return names;
}

namespace {

toml::value presetTable(const std::string& preset) {
  auto it = presets().find(preset);
  if (it == presets().end()) {
    std::string list;
    for (const auto& n : presetNames()) list += (list.empty() ? "" : ", ") + n;
    throw ConfigError("unknown preset \"" + preset + "\" (presets: " + list + ")");
  }
  return parseText(it->second, "preset " + preset);
}

void applySets(toml::value& root, const std::vector<std::string>& sets) {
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
    std::size_t pos = 0;
    while (true) {
      const std::size_t dot = key.find('.', pos);
      if (dot == std::string::npos) {
        node->as_table()[key.substr(pos)] = parsed;
        break;
      }
      node = &(node->as_table()[key.substr(pos, dot - pos)] = toml::table{});
      pos = dot + 1;
    }
    mergeInto(root, overlay);
  }
}

RunConfig finishConfig(const toml::value& root, const std::string& preset, const std::optional<std::string>& file,
                       bool resolvedInput) {
  Reader reader(root, nullptr);
  reader.resolvedInput = resolvedInput;
  RunConfig c = readAll(reader);
  reader.finish();
  c.preset = preset;
  c.resolved = reader.resolved;
  c.resolved["preset"] = preset;
  if (file) c.resolved["config_file"] = *file;
  return c;
}

/// A JSON value (a resolved configuration) as TOML.
toml::value fromJson(const nlohmann::json& j, const std::string& key) {
  switch (j.type()) {
    case nlohmann::json::value_t::object: {
      toml::value t = toml::table{};
      for (const auto& [k, v] : j.items()) t.as_table()[k] = fromJson(v, key.empty() ? k : key + "." + k);
      return t;
    }
    case nlohmann::json::value_t::array: {
      toml::value a = toml::array{};
      for (const auto& v : j) a.as_array().push_back(fromJson(v, key));
      return a;
    }
    case nlohmann::json::value_t::string: return toml::value(j.get<std::string>());
    case nlohmann::json::value_t::boolean: return toml::value(j.get<bool>());
    case nlohmann::json::value_t::number_integer: return toml::value(j.get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned: {
      const auto u = j.get<std::uint64_t>();
      if (u > std::uint64_t(std::numeric_limits<std::int64_t>::max())) throw ConfigError(key + " is too large");
      return toml::value(std::int64_t(u));
    }
    case nlohmann::json::value_t::number_float: return toml::value(j.get<double>());
    default: throw ConfigError(key + " has a value TOML cannot hold (" + std::string(j.type_name()) + ")");
  }
}

}  // namespace

RunConfig loadConfigText(const std::string& preset, const std::string& text, const std::string& name,
                         const std::vector<std::string>& sets) {
  toml::value root = presetTable(preset);
  mergeInto(root, parseText(text, name));
  applySets(root, sets);
  return finishConfig(root, preset, name, false);
}

RunConfig loadConfig(const std::string& preset, const std::optional<std::string>& file,
                     const std::vector<std::string>& sets) {
  toml::value root = presetTable(preset);
  if (file) {
    if (!std::filesystem::is_regular_file(*file))
      throw ConfigError("configuration file not found: " + *file);
    std::ifstream in(*file, std::ios::binary);
    if (!in) throw ConfigError("configuration file cannot be read: " + *file);
    std::ostringstream text;
    text << in.rdbuf();
    mergeInto(root, parseText(text.str(), *file));
  }
  applySets(root, sets);
  return finishConfig(root, preset, file, false);
}

RunConfig configFromResolved(const nlohmann::json& resolved) {
  if (!resolved.is_object() || !resolved.contains("preset") || !resolved["preset"].is_string())
    throw ConfigError("the saved configuration has no preset");
  const std::string preset = resolved["preset"].get<std::string>();
  std::optional<std::string> file;
  if (resolved.contains("config_file") && resolved["config_file"].is_string())
    file = resolved["config_file"].get<std::string>();
  nlohmann::json keys = resolved;
  keys.erase("preset");
  keys.erase("config_file");
  toml::value root = presetTable(preset);
  mergeInto(root, fromJson(keys, ""));
  RunConfig c = finishConfig(root, preset, file, true);
  if (c.resolved != resolved)
    throw ConfigError("the saved configuration does not read back the same (" + c.resolved.dump() + " vs " +
                      resolved.dump() + ")");
  return c;
}

std::vector<KeyDoc> documentedKeys() {
  std::vector<KeyDoc> docs;
  toml::value empty = toml::table{};
  Reader reader(empty, &docs);
  readAll(reader);
  // Model B keys are only read for model B: read them too.
  toml::value b = parseText("[model]\ntype = \"B\"\n", "preset docs");
  std::vector<KeyDoc> docsB;
  Reader readerB(b, &docsB);
  readAll(readerB);
  for (const auto& d : docsB)
    if (std::none_of(docs.begin(), docs.end(), [&](const KeyDoc& k) { return k.key == d.key; }))
      docs.push_back(d);
  return docs;
}

}  // namespace grainpile::app
