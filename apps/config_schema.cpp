#include "config_schema.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include "grainpile/core/constants.hpp"
#include "grainpile/core/error.hpp"

namespace grainpile::app {

using nlohmann::json;

std::string typeName(KeyType type) {
  switch (type) {
    case KeyType::Float: return "float";
    case KeyType::Integer: return "integer";
    case KeyType::Boolean: return "boolean";
    case KeyType::String: return "string";
    case KeyType::IntList: return "list of integers";
  }
  return "";
}

namespace {

std::string formatNumber(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

Range atLeast(double lo) { return {lo, std::nullopt, false, false, std::nullopt, std::nullopt}; }
Range closed(double lo, double hi) { return {lo, hi, false, false, std::nullopt, std::nullopt}; }
Range open(double lo, double hi) { return {lo, hi, true, true, std::nullopt, std::nullopt}; }
Range leftOpen(double lo, double hi) { return {lo, hi, true, false, std::nullopt, std::nullopt}; }   ///< (lo, hi]
Range rightOpen(double lo, double hi) { return {lo, hi, false, true, std::nullopt, std::nullopt}; }  ///< [lo, hi)
/// [lo, hi] of an integer key, exactly.
Range integers(std::int64_t lo, std::int64_t hi) {
  Range r = closed(double(lo), double(hi));
  r.intLo = lo;
  r.intHi = hi;
  return r;
}

// A key's member, as a generic lambda: FIELD(model.wallEta) reads and writes c.model.wallEta.
#define FIELD(member) [](auto& c) -> auto& { return c.member; }

template <class Ref>
KeySpec number(std::string key, Ref ref, std::string unit, Range range, std::string help,
               std::string rangeNote = "") {
  KeySpec k;
  k.key = std::move(key);
  k.type = KeyType::Float;
  k.unit = std::move(unit);
  k.range = range;
  k.rangeNote = std::move(rangeNote);
  k.help = std::move(help);
  k.get = [ref](const RunConfig& c) { return json(double(ref(c))); };
  k.set = [ref](RunConfig& c, const json& v) { ref(c) = v.get<double>(); };
  return k;
}

template <class Ref>
KeySpec integer(std::string key, Ref ref, Range range, std::string help, std::string rangeNote = "") {
  KeySpec k;
  k.key = std::move(key);
  k.type = KeyType::Integer;
  k.range = range;
  k.rangeNote = std::move(rangeNote);
  k.help = std::move(help);
  k.get = [ref](const RunConfig& c) { return json(std::int64_t(ref(c))); };
  k.set = [ref](RunConfig& c, const json& v) {
    ref(c) = static_cast<std::remove_reference_t<decltype(ref(c))>>(v.get<std::int64_t>());
  };
  return k;
}

template <class Ref>
KeySpec boolean(std::string key, Ref ref, std::string help) {
  KeySpec k;
  k.key = std::move(key);
  k.type = KeyType::Boolean;
  k.help = std::move(help);
  k.get = [ref](const RunConfig& c) { return json(bool(ref(c))); };
  k.set = [ref](RunConfig& c, const json& v) { ref(c) = v.get<bool>(); };
  return k;
}

template <class Ref>
KeySpec text(std::string key, Ref ref, std::string help) {
  KeySpec k;
  k.key = std::move(key);
  k.type = KeyType::String;
  k.help = std::move(help);
  k.get = [ref](const RunConfig& c) { return json(ref(c)); };
  k.set = [ref](RunConfig& c, const json& v) { ref(c) = v.get<std::string>(); };
  return k;
}

/// A string key naming one of several values of the member (an enum, or a bool).
template <class Ref, class E>
KeySpec choice(std::string key, Ref ref, std::vector<std::pair<std::string, E>> words, std::string help) {
  KeySpec k;
  k.key = std::move(key);
  k.type = KeyType::String;
  k.help = std::move(help);
  for (const auto& w : words) k.choices.push_back(w.first);
  k.get = [ref, words, name = k.key](const RunConfig& c) {
    for (const auto& [word, value] : words)
      if (ref(c) == value) return json(word);
    throw std::logic_error(name + " holds a value the schema has no word for");
  };
  k.set = [ref, words](RunConfig& c, const json& v) {
    for (const auto& [word, value] : words)
      if (v.get<std::string>() == word) ref(c) = value;
  };
  return k;
}

template <class Ref>
KeySpec intList(std::string key, Ref ref, std::string unit, Range range, std::string help, std::string rangeNote) {
  KeySpec k;
  k.key = std::move(key);
  k.type = KeyType::IntList;
  k.unit = std::move(unit);
  k.range = range;
  k.rangeNote = std::move(rangeNote);
  k.help = std::move(help);
  k.get = [ref](const RunConfig& c) { return json(ref(c)); };
  k.set = [ref](RunConfig& c, const json& v) { ref(c) = v.get<std::vector<int>>(); };
  return k;
}

KeySpec onlyFor(std::vector<ModelType> types, KeySpec k) {
  k.models = std::move(types);
  return k;
}

std::vector<KeySpec> buildSchema() {
  using observe::DisplacementMode;
  using observe::SurfaceRule;
  using protocol::IntegratorKind;
  using protocol::RoughnessSignal;
  const ModelType A = ModelType::A, B = ModelType::B, C = ModelType::C;
  std::vector<KeySpec> s;
  s.push_back(integer("seed", FIELD(seed), integers(0, kMaxSeed),
                      "seeds every random choice (preparation); same seed, same numbers; 63-bit, so that every seed reads back as given"));

  // [model], [grain], [base]: the System's ModelParams.
  s.push_back(choice("model.type", FIELD(model.type), std::vector<std::pair<std::string, ModelType>>{{"A", A}, {"B", B}, {"C", C}},
                     "A: exp-6 repulsion, dissipation at the walls; B: Hertz contact with restitution; C: B plus tangential "
                     "friction (Cundall-Strack spring, Coulomb limit) and rotation"));
  s.push_back(number("grain.radius", FIELD(model.grain.radius), "m", closed(1e-6, 1),
                     "disk radius r (sigma = 2 r); a micron powder to a boulder"));
  s.push_back(number("grain.mass", FIELD(model.grain.mass), "kg", closed(1e-18, 1e4),
                     "disk mass m; a micron grain (~1e-15 kg) to a boulder, with room on both sides"));
  s.push_back(number("model.gravity", FIELD(model.gravity), "m/s^2", closed(0, 1000),
                     "g; up to 100 times Earth's (a centrifuge)"));
  s.push_back(number("model.eta", FIELD(model.wallEta), "", closed(0, 1),
                     "fraction of the normal kinetic energy lost in a side-wall collision (> 0: the wall's elastic force times the eta "
                     "switch, for either model; 0: a mirror grain with the full pair law, model B's dashpot included)"));
  s.push_back(number("model.wall_switch_speed", FIELD(model.wallSwitchSpeed), "m/s", closed(0, 1000),
                     "speed away from the wall over which the wall force's factor turns from 1 to 1 - eta (C2 ramp; the default "
                     "keeps 1 - eta within 1e-3 at v = sqrt(g sigma) for any eta); 0: the literal switch at v_n = 0"));
  s.push_back(onlyFor({A}, number("model.epsilon", FIELD(model.exp6.epsilon), "J", closed(1e-30, 1e9),
                                    "model A: exp-6 energy scale eps (of the order of m g sigma and above: 1e-30 J is below a micron grain's, 1e9 J above a boulder's)")));
  s.push_back(onlyFor({A}, number("model.alpha", FIELD(model.exp6.alpha), "", leftOpen(6, 1000),
                                    "model A: exp-6 steepness alpha (typically 10 to 100; steeper needs steps too small to run)")));
  s.push_back(onlyFor({A}, choice("model.pair_evaluation", FIELD(model.exp6.evaluation),
                                std::vector<std::pair<std::string, PairEvaluation>>{{"table", PairEvaluation::Table},
                                                                                    {"exact", PairEvaluation::Exact}},
                                "model A: the exp-6 law from polynomials fitted to it at start-up (relative error below 1e-12; faster) "
                                "or with exp() per pair; runs differ in the last bits")));
  s.push_back(onlyFor({B, C}, number("model.normal_stiffness", FIELD(model.hertz.normalStiffness), "N/m^1.5", closed(1e-3, 1e15),
                                "model B: Hertz k_n (glass beads of a millimetre: about 1e9; the bounds leave many decades each way)")));
  s.push_back(onlyFor({B, C}, number("model.restitution", FIELD(model.hertz.restitution), "", leftOpen(0, 1),
                                "model B: restitution e of a head-on collision at the reference speed (1: no damping)")));
  s.push_back(onlyFor({B, C}, number("model.reference_speed", FIELD(model.hertz.referenceSpeed), "m/s", closed(0, 1000),
                                "model B: relative normal speed of the calibration collision; 0 means sqrt(g sigma), which needs model.gravity > 0")));
  s.push_back(onlyFor({B, C}, boolean("model.tsuji", FIELD(model.hertz.tsujiDamping),
                                 "model B: Tsuji-type damping ~ delta^(1/4) (e independent of speed, force continuous at contact)")));
  s.push_back(onlyFor({C}, number("model.friction", FIELD(model.friction.friction), "", closed(0, 1e6),
                                "model C: Coulomb friction coefficient mu of every contact (grain, base, walls): |F_t| <= mu F_n")));
  s.push_back(onlyFor({C}, number("model.tangential_stiffness", FIELD(model.friction.tangentialStiffness), "", leftOpen(0, 100),
                                "model C: kappa, the tangential spring k_t = kappa dF_n/d(overlap), on the Hertz contact's normal "
                                "stiffness at the current overlap (2/7: the ratio common in DEM)")));
  s.push_back(onlyFor({C}, number("model.tangential_damping", FIELD(model.friction.tangentialDamping), "", closed(0, 10),
                                "model C: zeta_t, the tangential dashpot as a fraction of critical damping of k_t on the contact's "
                                "tangential mass m_c / 3 (a disk's, rotation included)")));
  s.push_back(number("model.settling_drag_rate", FIELD(model.settlingDragRate), "1/s", closed(0, 1e6),
                     "global viscous drag during settling and quenches (protocol.quench_time) only (e.g. 100 for disordered model A piles)"));
  s.push_back(number("model.neighbour_skin", FIELD(model.neighbourSkin), "sigma", leftOpen(0, 1), "neighbour-list skin"));
  s.push_back(number("model.max_overlap", FIELD(model.maxOverlapFraction), "sigma", open(0, 1),
                     "a pair overlap beyond this stops the run as a blow-up"));
  s.push_back(choice("base.type", FIELD(model.base.type),
                     std::vector<std::pair<std::string, BaseType>>{{"row", BaseType::ImmobileRow}, {"cosine", BaseType::Cosine}},
                     "corrugation: immobile row of virtual grains, or analytic V0 (1 - cos(2 pi x / sigma)) with a floor"));
  s.push_back(number("base.amplitude", FIELD(model.base.cosineAmplitude), "J", closed(0, 1e9),
                     "V0 of the cosine base (default: same barrier as the immobile row)"));

  // [pile]: PileParams, or a state file instead.
  s.push_back(intList("pile.layers", FIELD(pile.layerCounts), "grains", integers(3, 100000),
                      "grains per layer, from the bottom (the paper's 298/300/298/300 from the surface); the whole pile within the "
                      "grain budget of the run (see --allow-large)",
                      "at least 1 layer, each in [3, 100000] grains"));
  s.push_back(number("pile.box_width", FIELD(pile.boxWidthSigma), "sigma", closed(0, 1e6),
                     "box width between the side walls, independent of the spacing and the size spread; 0: the longest layer "
                     "of pile.layers (the paper's 300); each layer holds as many of its grains as fit at the lattice constant"));
  s.push_back(number("pile.spacing_factor", FIELD(pile.spacingFactor), "", closed(1, 2),
                     "lattice constant / (sigma (1 + size_spread)) (> 1: grains start apart and settle); the box keeps its width"));
  s.push_back(number("pile.displacement_amplitude", FIELD(pile.displacementAmplitude), "m", closed(0, 1), "uniform random displacement per axis"));
  s.push_back(number("pile.velocity_amplitude", FIELD(pile.velocityAmplitude), "m/s", closed(0, 1000), "uniform random velocity per axis"));
  s.push_back(number("pile.vacancy_fraction", FIELD(pile.vacancyFraction), "", closed(0, 0.5), "fraction of grains removed at random"));
  s.push_back(number("pile.size_spread", FIELD(pile.sizeSpread), "", closed(0, 0.2), "radii uniform in r (1 +- spread)"));
  s.push_back(number("pile.max_initial_overlap", FIELD(pile.maxInitialOverlap), "", rightOpen(0, 0.5),
                     "largest overlap allowed in the prepared state, as a fraction of the pair's contact distance"));
  s.push_back(choice("pile.order", FIELD(pile.orderAlongX), std::vector<std::pair<std::string, bool>>{{"layers", false}, {"x", true}},
                     "grain numbering: layer by layer, or along x across the layers (what integrator.threads = 2 needs); the same pile, other last bits"));
  s.push_back(text("pile.initial_state", FIELD(initialState),
                   "CSV of positions and velocities (as written in state_*.csv) instead of the lattice; relative paths from the working directory"));

  // [protocol]: ProtocolParams.
  s.push_back(number("protocol.settle_time", FIELD(protocol.settleTime), "s", closed(0, 1e4),
                     "longest settling stage before the first tilt (0: none); at most 1e4 s (hours of simulated time)"));
  s.push_back(number("protocol.quench_time", FIELD(protocol.quenchTime), "s", closed(0, 1e4),
                     "after a tilt that reached protocol.t_max still moving: the settling drag at that tilt until "
                     "motion is arrested or this time, so that the next tilt starts from rest (0: none, the default; "
                     "part of the protocol: it changes the dynamics)"));
  s.push_back(number("protocol.tilt_start", FIELD(protocol.tiltStartDeg), "deg", rightOpen(0, 89), "Theta_0: tilt of the settling stage"));
  s.push_back(number("protocol.tilt_step", FIELD(protocol.tiltStepDeg), "deg", closed(1e-3, 45),
                     "tilt increment; at least 0.001 deg (finer steps are below the angle's last digits in the outputs)"));
  s.push_back(number("protocol.tilt_max", FIELD(protocol.tiltMaxDeg), "deg", rightOpen(0, 89), "last tilt tried",
                     "in [protocol.tilt_start, 89) deg"));
  s.push_back(number("protocol.t_max", FIELD(protocol.tiltDuration), "s", leftOpen(0, 1e4), "longest evolution at one tilt (at most 1e4 s)"));
  s.push_back(number("protocol.min_time", FIELD(protocol.minTiltDuration), "s", atLeast(0), "no arrest test before this time in a tilt",
                     "in [0, protocol.t_max] s"));
  s.push_back(number("protocol.arrest_speed", FIELD(protocol.arrestSpeed), "m/s", closed(0, 1000),
                     "motion is arrested when KE < (1/2) sum m v^2 at this speed"));
  s.push_back(number("protocol.post_onset_time", FIELD(protocol.postOnsetTime), "s", closed(0, 1e4), "evolution after the layer-sliding onset"));
  s.push_back(number("protocol.check_interval", FIELD(protocol.checkInterval), "s", closed(1e-9, 1e4),
                     "interval of energy rows, progress, blow-up checks and stop requests (observation only: it does "
                     "not change the trajectory); at least 1e-9 s (below any step), and "
                     "protocol.t_max / protocol.check_interval energy rows per tilt within the run's budget",
                     "in [1e-09, protocol.t_max] s"));
  s.push_back(number("protocol.arrest_interval", FIELD(protocol.arrestInterval), "s", closed(1e-9, 1e4),
                     "interval of the arrest test (kinetic energy below the arrest energy ends a stage); part of the "
                     "protocol: it decides when a stage ends",
                     "in [1e-09, protocol.t_max] s"));

  // [observe]: ObserveParams (observables and the events they define) and the D(s) binning.
  s.push_back(number("observe.sample_interval", FIELD(observe.sampleInterval), "s", closed(1e-9, 1e4),
                     "D(s) sample grid (the paper's tau0); at least 1e-9 s (below any step), and the samples per tilt x "
                     "surface grains within the run's budget"));
  s.push_back(choice("observe.displacement", FIELD(observe.displacement),
                     std::vector<std::pair<std::string, DisplacementMode>>{{"net", DisplacementMode::Net}, {"path", DisplacementMode::PathLength}},
                     "s: net displacement |r(t) - r(t0)| or path length"));
  s.push_back(number("observe.path_resolution", FIELD(observe.pathResolution), "s", atLeast(0),
                     "path-length sampling interval (0: the sample grid)", "in [0, observe.sample_interval] s"));
  s.push_back(choice("observe.surface", FIELD(observe.surface),
                     std::vector<std::pair<std::string, std::optional<SurfaceRule>>>{
                         {"auto", std::nullopt}, {"lattice", SurfaceRule::Lattice}, {"geometric", SurfaceRule::Geometric}},
                     "surface rule: lattice top row, geometric (uncovered grains), auto = lattice for the perfect lattice"));
  s.push_back(number("observe.roughness_window", FIELD(observe.roughnessWindow), "s", closed(1e-9, 1e4), "Delta of Eq. 6-7"));
  s.push_back(integer("observe.roughness_snapshots", FIELD(observe.roughnessSnapshots), closed(2, 1000), "snapshots per window in Eq. 6-7"));
  s.push_back(choice("observe.roughness_signal", FIELD(observe.roughnessSignal),
                     std::vector<std::pair<std::string, RoughnessSignal>>{{"top_layer", RoughnessSignal::SurfaceWidth}, {"eq6", RoughnessSignal::Eq6}},
                     "signal R of the filtered roughness z (its minima: roughness_minima, t_W_filtered_s): top-layer width, or one-snapshot Eq. 6"));
  s.push_back(number("observe.filter_time", FIELD(observe.filterTime), "s", leftOpen(0, 1e4), "time constant of the filtered roughness"));
  s.push_back(number("observe.minimum_skip_time", FIELD(observe.minimumRule.skipTime), "s", closed(0, 1e4),
                     "t_W rule: minima before this time in the tilt are not candidates (the tilt step's transient)"));
  s.push_back(number("observe.minimum_breathing_window", FIELD(observe.minimumRule.breathingWindow), "s",
                     leftOpen(0, 1e4), "t_W rule: half-width of the window the breathing prominence is measured in"));
  s.push_back(number("observe.minimum_prominence_factor", FIELD(observe.minimumRule.prominenceFactor), "",
                     closed(1, 1e6), "t_W rule: a real minimum's prominence is at least this many times the breathing's"));
  s.push_back(integer("observe.minimum_breathing_count", FIELD(observe.minimumRule.minBreathingMinima), integers(1, 1000),
                      "t_W rule: other minima within the breathing window needed to judge a candidate"));
  s.push_back(number("observe.onset_distance", FIELD(observe.onsetDistance), "sigma", leftOpen(0, 1e6), "onset: downslope displacement to pass"));
  s.push_back(number("observe.onset_quantile", FIELD(observe.onsetQuantile), "", open(0, 1),
                     "onset: fraction of surface grains that must pass it (0.5: the median)"));
  {
    KeySpec k;  // a list of grain indices (std::size_t), empty allowed
    k.key = "observe.trajectory";
    k.type = KeyType::IntList;
    k.range = integers(0, 100000);
    k.rangeNote = "each in [0, number of grains - 1]";
    k.help = "grains whose x, y, vx, vy are written to trajectory.csv in every tilt, by index (the rows of the "
             "state file or state_initial.csv, from 0); [] (default): none";
    k.emptyListAllowed = true;
    k.get = [](const RunConfig& c) { return json(c.observe.trajectoryGrains); };
    k.set = [](RunConfig& c, const json& v) {
      const auto ids = v.get<std::vector<std::int64_t>>();
      c.observe.trajectoryGrains.assign(ids.begin(), ids.end());
    };
    s.push_back(std::move(k));
  }
  s.push_back(number("observe.trajectory_interval", FIELD(observe.trajectoryInterval), "s", closed(1e-9, 1e4),
                     "sample grid of trajectory.csv (from each tilt's start); the rows per tilt within the run's budget"));
  s.push_back(number("observe.commencement_speed", FIELD(observe.commencementSpeed), "m/s", leftOpen(0, 1000),
                     "t_aval: the last time before the onset's detection that the surface grains' onset_quantile downslope "
                     "velocity rose through this speed (about 0.01 sqrt(g sigma))"));
  s.push_back(number("observe.bin_width", FIELD(binWidth), "m", leftOpen(0, 1),
                     "D(s) bin width (default " + formatNumber(kBinWidthRadiiModelA) + " r for model A, " +
                         formatNumber(kBinWidthRadiiModelB) + " r for model B)"));

  // [integrator]: IntegratorParams, and the threads of a Verlet step.
  s.push_back(choice("integrator.method", FIELD(integrator.kind),
                     std::vector<std::pair<std::string, IntegratorKind>>{{"verlet", IntegratorKind::Verlet}, {"arkode", IntegratorKind::Arkode}},
                     "fixed-step velocity Verlet or ARKODE explicit RK with error control"));
  s.push_back(integer("integrator.threads", FIELD(integrator.verlet.threads), closed(1, 2),
                      "threads of a Verlet step (bitwise the same results; 2 keep the second core busy while a run steps)", "1 or 2"));
  s.push_back(number("integrator.dt", FIELD(integrator.verlet.timeStep), "s", leftOpen(0, 1e-3), "Verlet step"));
  s.push_back(text("integrator.table", FIELD(integrator.arkode.table),
                   "ARKODE Butcher table (e.g. BOGACKI_SHAMPINE_4_2_3, VERNER_8_5_6, FEHLBERG_13_7_8)"));
  s.push_back(number("integrator.rtol", FIELD(integrator.arkode.relativeTolerance), "", open(0, 1), "ARKODE relative tolerance"));
  s.push_back(number("integrator.atol_position", FIELD(integrator.arkode.absoluteTolerancePosition), "m", leftOpen(0, 1),
                     "ARKODE absolute tolerance of positions"));
  s.push_back(number("integrator.atol_velocity", FIELD(integrator.arkode.absoluteToleranceVelocity), "m/s", leftOpen(0, 1000),
                     "ARKODE absolute tolerance of velocities"));
  s.push_back(number("integrator.max_step", FIELD(integrator.arkode.maxStep), "s", leftOpen(0, 1),
                     "ARKODE largest step (a tenth of the shortest contact time)"));
  s.push_back(number("integrator.fixed_step", FIELD(integrator.arkode.fixedStep), "s", atLeast(0),
                     "ARKODE fixed step without error control (0: adaptive); for convergence studies",
                     "in [0, integrator.max_step] s"));
  s.push_back(number("integrator.restart_interval", FIELD(integrator.restartInterval), "s", closed(0, 1e4),
                     "ARKODE: a new integrator every this much simulated time inside a stage (0: only at stage "
                     "starts); checkpoint.interval > 0 with ARKODE must be a whole multiple of it"));

  // [output], [checkpoint]: what the run writes.
  s.push_back(boolean("output.snapshots", FIELD(output.snapshots), "write extended-XYZ snapshots at each tilt's end and at the onset"));
  s.push_back(number("checkpoint.interval", FIELD(protocol.checkpointInterval), "s", closed(0, 1e4),
                     "checkpoints inside a stage every this much simulated time, a whole multiple of protocol.check_interval "
                     "(0: at the end of settling and of every tilt only); does not change the trajectory (with ARKODE a "
                     "whole multiple of integrator.restart_interval)"));
  return s;
}

#undef FIELD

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

}  // namespace

bool Range::contains(double value) const {
  if (!std::isfinite(value)) return false;
  if (lo && (loOpen ? !(value > *lo) : !(value >= *lo))) return false;
  if (hi && (hiOpen ? !(value < *hi) : !(value <= *hi))) return false;
  return true;
}

bool Range::containsInteger(std::int64_t value) const {
  if (intLo && value < *intLo) return false;
  if (intHi && value > *intHi) return false;
  if (intLo || intHi) return true;
  return contains(double(value));
}

std::string Range::text() const {
  if (intLo && intHi) return "in [" + std::to_string(*intLo) + ", " + std::to_string(*intHi) + "]";
  if (lo && hi)
    return "in " + std::string(loOpen ? "(" : "[") + formatNumber(*lo) + ", " + formatNumber(*hi) + (hiOpen ? ")" : "]");
  if (lo) return (loOpen ? "> " : ">= ") + formatNumber(*lo);
  if (hi) return (hiOpen ? "< " : "<= ") + formatNumber(*hi);
  return "";
}

std::string KeySpec::allowed() const {
  if (!rangeNote.empty()) return rangeNote;
  if (!choices.empty()) {
    std::string list;
    for (const auto& c : choices) list += (list.empty() ? "" : " | ") + c;
    return list;
  }
  const std::string r = range.text();
  if (r.empty() || unit.empty()) return r;
  return r + " " + unit;
}

const std::vector<KeySpec>& schema() {
  static const std::vector<KeySpec> table = buildSchema();
  return table;
}

const KeySpec* findKey(const std::string& key) {
  for (const KeySpec& k : schema())
    if (k.key == key) return &k;
  return nullptr;
}

const std::vector<RenamedKey>& renamedKeys() {
  static const std::vector<RenamedKey> table = {
      {"prepare.settle_time", "protocol.settle_time"},
      {"prepare.drag_rate", "model.settling_drag_rate"},
      {"numerics.neighbour_skin", "model.neighbour_skin"},
      {"numerics.max_overlap", "model.max_overlap"},
      {"numerics.threads", "integrator.threads"},
      {"events.roughness", "observe.roughness_signal"},
      {"events.filter_time", "observe.filter_time"},
      {"events.onset_distance", "observe.onset_distance"},
      {"events.onset_quantile", "observe.onset_quantile"},
  };
  return table;
}

std::string suggestKey(const std::string& unknown) {
  std::string best;
  std::size_t bestDistance = 1000;
  for (const KeySpec& k : schema()) {
    const std::size_t d = editDistance(unknown, k.key);
    if (d < bestDistance) bestDistance = d, best = k.key;
  }
  return bestDistance <= std::max<std::size_t>(3, unknown.size() / 3) ? best : "";
}

RunConfig builtInDefaults(ModelType type, double grainRadius) {
  RunConfig d;
  d.model.type = type;
  d.model.grain.radius = grainRadius;
  if (hertzian(type)) d.model.wallEta = 0.0;  // models B, C: elastic side walls (the struct holds A's)
  d.binWidth = (type == ModelType::A ? kBinWidthRadiiModelA : kBinWidthRadiiModelB) * grainRadius;
  return d;
}

std::string KeySpec::modelsText() const {
  std::string out;
  for (std::size_t k = 0; k < models.size(); ++k) {
    if (k > 0) out += k + 1 == models.size() ? " and " : ", ";
    out += modelName(models[k]);
  }
  return out;
}

json builtInDefault(const KeySpec& spec, ModelType type) {
  return spec.get(builtInDefaults(type, GrainParams{}.radius));
}

std::optional<std::int64_t> parseInteger(const std::string& text) {
  std::size_t i = 0;
  bool negative = false;
  if (i < text.size() && (text[i] == '+' || text[i] == '-')) negative = text[i++] == '-';
  unsigned base = 10;
  if (text.size() - i > 2 && text[i] == '0' && (text[i + 1] == 'x' || text[i + 1] == 'o' || text[i + 1] == 'b')) {
    if (negative || text[0] == '+') return std::nullopt;  // TOML: no sign before a prefix
    base = text[i + 1] == 'x' ? 16 : text[i + 1] == 'o' ? 8 : 2;
    i += 2;
  }
  // The magnitude, up to 2^63 (the magnitude of INT64_MIN).
  const std::uint64_t limit = std::uint64_t(INT64_MAX) + (negative ? 1 : 0);
  std::uint64_t magnitude = 0;
  bool digits = false, lastUnderscore = false;
  for (; i < text.size(); ++i) {
    const char ch = text[i];
    if (ch == '_') {
      if (!digits || lastUnderscore) return std::nullopt;
      lastUnderscore = true;
      continue;
    }
    unsigned d;
    if (ch >= '0' && ch <= '9') d = unsigned(ch - '0');
    else if (ch >= 'a' && ch <= 'f') d = unsigned(ch - 'a' + 10);
    else if (ch >= 'A' && ch <= 'F') d = unsigned(ch - 'A' + 10);
    else return std::nullopt;
    if (d >= base) return std::nullopt;
    if (magnitude > (limit - d) / base) return std::nullopt;  // would pass the limit
    magnitude = magnitude * base + d;
    digits = true;
    lastUnderscore = false;
  }
  if (!digits || lastUnderscore) return std::nullopt;
  if (negative) return magnitude == std::uint64_t(INT64_MAX) + 1 ? INT64_MIN : -std::int64_t(magnitude);
  return std::int64_t(magnitude);
}

std::int64_t integerOption(const std::string& option, const std::string& text, std::int64_t lo, std::int64_t hi) {
  const std::optional<std::int64_t> value = parseInteger(text);
  if (!value || *value < lo || *value > hi)
    throw ConfigError(option + " must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "] (got " +
                      (text.empty() ? "\"\"" : text) + ")");
  return *value;
}

void checkSeedRange(std::int64_t first, std::int64_t count) {
  if (first < 0 || first > kMaxSeed)
    throw ConfigError("--seed0 must be in [0, " + std::to_string(kMaxSeed) + "] (got " + std::to_string(first) + ")");
  if (count < 1) throw ConfigError("--seeds must be >= 1 (got " + std::to_string(count) + ")");
  if (count - 1 > kMaxSeed - first)
    throw ConfigError("--seed0 + --seeds - 1 must be <= " + std::to_string(kMaxSeed) + " (the largest seed; got --seed0 " +
                      std::to_string(first) + " and --seeds " + std::to_string(count) + ")");
}

std::vector<BudgetItem> runBudget(const RunConfig& c) {
  std::vector<BudgetItem> items;
  double grains = 0;
  if (c.initialState.empty())
    for (int n : c.pile.layerCounts) grains += n;
  items.push_back({"grains", "the sum of pile.layers", "pile.layers", grains, 100000});
  const double tilts = std::floor((c.protocol.tiltMaxDeg - c.protocol.tiltStartDeg) / c.protocol.tiltStepDeg + 1e-9) + 1;
  items.push_back({"tilts", "(protocol.tilt_max - protocol.tilt_start) / protocol.tilt_step + 1",
                   "protocol.tilt_step, protocol.tilt_start or protocol.tilt_max", tilts, 10000});
  const double tiltTime = c.protocol.tiltDuration;
  items.push_back({"energy rows per tilt", "protocol.t_max / protocol.check_interval",
                   "protocol.check_interval or protocol.t_max", tiltTime / c.protocol.checkInterval, 1e6});
  const double settleRows = c.protocol.settleTime / c.protocol.checkInterval;
  items.push_back({"energy rows of the settling stage", "protocol.settle_time / protocol.check_interval",
                   "protocol.check_interval or protocol.settle_time", settleRows, 1e6});
  // Surface grains: the top layer of a lattice pile (a state file's pile is bounded by its file).
  const double surface = c.initialState.empty() && !c.pile.layerCounts.empty() ? double(c.pile.layerCounts.back()) : 0;
  items.push_back({"D(s) samples per tilt x surface grains", "protocol.t_max / observe.sample_interval x the top layer of pile.layers",
                   "observe.sample_interval, protocol.t_max or pile.layers", tiltTime / c.observe.sampleInterval * surface, 1e7});
  if (c.observe.displacement == observe::DisplacementMode::PathLength && c.observe.pathResolution > 0)
    items.push_back({"path-length samples per tilt", "protocol.t_max / observe.path_resolution",
                     "observe.path_resolution or protocol.t_max", tiltTime / c.observe.pathResolution, 1e8});
  items.push_back({"trajectory values per tilt", "protocol.t_max / observe.trajectory_interval x 4 x the grains of observe.trajectory",
                   "observe.trajectory_interval, protocol.t_max or observe.trajectory",
                   tiltTime / c.observe.trajectoryInterval * 4.0 * double(c.observe.trajectoryGrains.size()), 1e8});
  items.push_back({"roughness snapshots per tilt", "protocol.t_max / observe.roughness_window x observe.roughness_snapshots",
                   "observe.roughness_window or protocol.t_max",
                   tiltTime / c.observe.roughnessWindow * c.observe.roughnessSnapshots, 1e7});
  return items;
}

void checkBudget(const RunConfig& config, const std::string& allowFlag) {
  for (const BudgetItem& item : runBudget(config)) {
    if (std::isfinite(item.value) && item.value <= item.limit) continue;
    std::ostringstream msg;
    msg.precision(6);
    msg << "the run would have " << item.value << " " << item.what << " (" << item.formula << "), over the budget of "
        << item.limit << ": change " << item.keys << ", or pass " << allowFlag << " to run it anyway";
    throw ConfigError(msg.str());
  }
}

std::string formatValue(const json& value) {
  if (value.is_number_float()) return formatNumber(value.get<double>());
  if (value.is_array()) {
    std::string out = "[";
    for (std::size_t i = 0; i < value.size(); ++i) out += (i ? ", " : "") + formatValue(value[i]);
    return out + "]";
  }
  return value.dump();
}

}  // namespace grainpile::app
