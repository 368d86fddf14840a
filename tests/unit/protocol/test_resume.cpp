#include <catch2/catch.hpp>

#include <bit>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "grainpile/analysis/roughness_minimum.hpp"
#include "grainpile/engine/force_engine.hpp"
#include "../model/model_fixtures.hpp"
#include "grainpile/core/error.hpp"
#include "grainpile/protocol/tilt_protocol.hpp"

using namespace grainpile;
using namespace grainpile::protocol;

namespace {

std::string bits(double v) {
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(std::bit_cast<std::uint64_t>(v)));
  return buf;
}

std::string bits(const analysis::ProminentMinimum& m) {
  return std::to_string(m.found) + " " + bits(m.time) + " " + bits(m.value) + " " + bits(m.prominence) + " " +
         bits(m.breathing) + " " + std::to_string(m.candidates) + " " + std::to_string(m.judged);
}

/// Records every row the protocol delivers, exactly, and every checkpoint with the row count
/// at that point.
class Recorder final : public ProtocolSink {
 public:
  std::vector<std::string> rows;
  std::vector<std::pair<ProtocolState, std::size_t>> checkpoints;
  std::vector<CheckpointReason> reasons;
  std::map<double, std::vector<observe::RoughnessSample>> roughness;  ///< the rows of each tilt
  long stopAfter = -1;  ///< request a stop after this many stopRequested() calls

  void onSettled(const SettleResult& r, const State& s) override {
    rows.push_back("settled " + bits(r.duration) + " " + bits(s.values[0]));
  }
  void onTiltStart(double tilt, const State& s, const observe::SurfaceSets& sets) override {
    rows.push_back("start " + bits(tilt) + " " + bits(s.values[1]) + " " + std::to_string(sets.surface.size()));
  }
  void onDisplacements(double tilt, double t, const std::string& tag, const std::vector<std::size_t>&,
                       const std::vector<double>& s) override {
    std::string row = "disp ";
    row += tag;
    row += ' ';
    row += bits(tilt);
    row += ' ';
    row += bits(t);
    for (double v : s) {
      row += ' ';
      row += bits(v);
    }
    rows.push_back(row);
  }
  void onRoughness(double tilt, double t, double w, double top) override {
    rows.push_back("rough " + bits(tilt) + " " + bits(t) + " " + bits(w) + " " + bits(top));
    roughness[tilt].push_back({t, w, top});
  }
  void onEnergy(double tilt, double t, double k, double u, double z) override {
    rows.push_back("energy " + bits(tilt) + " " + bits(t) + " " + bits(k) + " " + bits(u) + " " + bits(z));
  }
  void onTiltEnd(const TiltResult& r, const State& s) override {
    rows.push_back("end " + bits(r.tiltDeg) + " " + bits(r.duration) + " " + std::to_string(r.work.steps) + " " +
                   std::to_string(r.roughnessMinima.size()) + " " + bits(s.values[2]) + " W " + bits(r.minimumW) +
                   " surface " + bits(r.minimumSurface));
  }
  void onCheckpoint(const ProtocolState& ps, CheckpointReason reason) override {
    checkpoints.emplace_back(ps, rows.size());
    reasons.push_back(reason);
  }
  bool stopRequested() override { return stopAfter >= 0 && stopAfter-- == 0; }
};

struct Setup {
  ModelParams model = test::modelParams(ModelType::A, 0.95);
  model::Pile pile;
  ProtocolParams protocol;
  ObserveParams observe;
  IntegratorParams integrator;

  explicit Setup(IntegratorKind kind) {
    PileParams p;
    p.layerCounts = {8, 7, 8, 7};
    p.spacingFactor = 1.02;
    p.displacementAmplitude = 1.5e-5;
    p.seed = 5;
    pile = model::buildPile(p, GrainParams{});
    model.settlingDragRate = 100.0;
    protocol.settleTime = 0.02;
    protocol.tiltStartDeg = 24.0;
    protocol.tiltStepDeg = 4.0;
    protocol.tiltMaxDeg = 32.0;
    protocol.tiltDuration = 0.03;
    protocol.minTiltDuration = 0.01;
    protocol.postOnsetTime = 0.01;
    protocol.checkpointInterval = 0.005;
    observe.sampleInterval = 0.005;
    observe.roughnessWindow = 0.005;
    integrator.kind = kind;
    integrator.verlet.timeStep = 5e-6;
    integrator.arkode.relativeTolerance = 1e-4;
    integrator.restartInterval = 0.005;  // ARKODE: its checkpoints lie on its restarts
  }
  TiltProtocol make() const { return TiltProtocol(model, pile, protocol, observe, integrator); }
};

/// Resumes from the k-th checkpoint of `whole` and requires the rest of its rows bitwise;
/// returns the resumed run's result.
RunResult requireResumesBitwise(const Setup& setup, const Recorder& whole, std::size_t k) {
  CAPTURE(k);
  const auto& [ps, count] = whole.checkpoints[k];
  Recorder rest;
  const RunResult resumed = setup.make().resume(ps, rest);
  REQUIRE(rest.rows.size() == whole.rows.size() - count);
  for (std::size_t r = 0; r < rest.rows.size(); ++r) REQUIRE(rest.rows[r] == whole.rows[count + r]);
  return resumed;
}

}  // namespace

TEST_CASE("A run resumed from any checkpoint delivers bitwise what the uninterrupted run did", "[protocol]") {
  for (IntegratorKind kind : {IntegratorKind::Verlet, IntegratorKind::Arkode}) {
    CAPTURE(kind == IntegratorKind::Verlet ? "verlet" : "arkode");
    const Setup setup(kind);
    Recorder whole;
    const RunResult full = setup.make().run(whole);
    REQUIRE_FALSE(full.interrupted);
    REQUIRE(whole.checkpoints.size() > 6);
    // Stage ends and interval positions inside the settling stage and inside tilts.
    bool sawSettle = false, sawTilt = false, sawBetween = false;
    for (const auto& [ps, count] : whole.checkpoints) {
      sawSettle |= ps.stage == Stage::Settle;
      sawTilt |= ps.stage == Stage::InTilt;
      sawBetween |= ps.stage == Stage::BetweenTilts;
    }
    REQUIRE((sawSettle && sawTilt && sawBetween));
    REQUIRE(whole.checkpoints.back().first.stage == Stage::Finished);
    // Resume from the first position inside settling, the first inside a tilt, the first
    // between tilts and the last inside a tilt (each resume runs the rest of the protocol).
    std::vector<std::size_t> picks;
    auto first = [&](Stage stage) {
      for (std::size_t k = 0; k < whole.checkpoints.size(); ++k)
        if (whole.checkpoints[k].first.stage == stage) return k;
      return whole.checkpoints.size();
    };
    picks = {first(Stage::Settle), first(Stage::InTilt), first(Stage::BetweenTilts)};
    for (std::size_t k = whole.checkpoints.size(); k-- > 0;)
      if (whole.checkpoints[k].first.stage == Stage::InTilt) {
        picks.push_back(k);
        break;
      }
    for (std::size_t k : picks) {
      const RunResult resumed = requireResumesBitwise(setup, whole, k);
      REQUIRE(resumed.tilts.size() == full.tilts.size());
      REQUIRE(resumed.work.steps == full.work.steps);
      REQUIRE(resumed.avalanche == full.avalanche);
      REQUIRE(resumed.avalancheTime == full.avalancheTime);
    }
  }
}

TEST_CASE("A stop request ends the run at the next chunk with a checkpoint that resumes it", "[protocol]") {
  const Setup setup(IntegratorKind::Verlet);
  Recorder first;
  first.stopAfter = 30;  // inside the first tilt (20 settling chunks)
  const RunResult stopped = setup.make().run(first);
  REQUIRE(stopped.interrupted);
  REQUIRE(first.reasons.back() == ProtocolSink::CheckpointReason::Interrupt);
  const ProtocolState& at = first.checkpoints.back().first;
  REQUIRE(at.stage == Stage::InTilt);
  Recorder rest;
  const RunResult done = setup.make().resume(at, rest);
  REQUIRE_FALSE(done.interrupted);
  REQUIRE(done.tilts.size() >= 1);
  REQUIRE(rest.checkpoints.back().first.stage == Stage::Finished);
  // Verlet's checkpoint carries its step state: the interrupted and resumed run delivers
  // bitwise what an uninterrupted one does.
  Recorder whole;
  setup.make().run(whole);
  const std::size_t count = first.checkpoints.back().second;
  REQUIRE(first.rows.size() == count);
  REQUIRE(rest.rows.size() == whole.rows.size() - count);
  for (std::size_t r = 0; r < rest.rows.size(); ++r) REQUIRE(rest.rows[r] == whole.rows[count + r]);
}

TEST_CASE("Resuming refuses a state that does not fit the pile", "[protocol]") {
  const Setup setup(IntegratorKind::Verlet);
  ProtocolState ps = setup.make().initialState();
  ps.state = State(3);
  Recorder sink;
  REQUIRE_THROWS_WITH(setup.make().resume(ps, sink), Catch::Contains("the checkpoint does not fit this run"));
}

TEST_CASE("Checkpoint intervals must be whole multiples of the check interval", "[protocol]") {
  ProtocolParams p;
  p.checkpointInterval = 0.0125;
  REQUIRE_THROWS_WITH(p.validate(), Catch::Contains("checkpoint.interval must be 0 or a whole multiple of protocol.check_interval"));
  p.checkpointInterval = -1;
  REQUIRE_THROWS_WITH(p.validate(), Catch::Contains("checkpoint.interval must be >= 0 s"));
  p.checkpointInterval = 0.05;
  REQUIRE_NOTHROW(p.validate());
}

TEST_CASE("ARKODE checkpoints inside a stage must lie on its restart positions", "[protocol]") {
  Setup setup(IntegratorKind::Arkode);
  for (double restart : {0.0, 0.002}) {
    CAPTURE(restart);
    setup.integrator.restartInterval = restart;
    REQUIRE_THROWS_WITH(setup.make(), Catch::Contains("checkpoint.interval = 0.005 s with integrator.method = \"arkode\" must be a whole "
                                                      "multiple of integrator.restart_interval"));
  }
  setup.integrator.restartInterval = 0.0025;
  REQUIRE_NOTHROW(setup.make());
  setup.integrator.kind = IntegratorKind::Verlet;  // Verlet saves its step state: no restarts needed
  setup.integrator.restartInterval = 0.0;
  REQUIRE_NOTHROW(setup.make());
}

TEST_CASE("Kinetic energy beyond ten times the energy budget stops the run naming the fastest grain", "[protocol]") {
  const model::Pile pile = test::smallPile({6, 5}, 0.0);
  model::System system(test::modelParams(ModelType::A, 0.95), pile);
  system.setTilt(0.3);
  State s = pile.initial;
  // The lowest potential energy bounds the potential energy of the state from below.
  engine::ForceEngine engine(system);
  REQUIRE(system.lowestPotentialEnergy() < engine.potentialEnergy(s.data()));
  const double budget = system.kineticEnergy(s.data()) + engine.potentialEnergy(s.data()) - system.lowestPotentialEnergy();
  REQUIRE_NOTHROW(system.checkKineticEnergy(0.5, s.data(), 10 * budget));
  s.velX()[4] = 50.0;  // 0.55 J on one grain
  try {
    system.checkKineticEnergy(0.5, s.data(), 10 * budget);
    FAIL("no blow-up reported");
  } catch (const NumericalError& e) {
    REQUIRE(e.grain() == 4);
    REQUIRE(e.time() == 0.5);
    // The model names no integrator setting; the protocol adds the integrator's hint.
    REQUIRE_THAT(std::string(e.what()), Catch::Contains("kinetic energy") && Catch::Contains("fastest"));
  }
}

namespace {

/// The minimum rule on one signal of rows: 0 W of Eq. 6-7, 1 the surface width.
analysis::ProminentMinimum ruleOn(const std::vector<observe::RoughnessSample>& rows, int signal,
                                  const analysis::MinimumRule& rule) {
  std::vector<double> t, w;
  for (const auto& row : rows) {
    t.push_back(row.time);
    w.push_back(signal == 0 ? row.roughness : row.surfaceWidth);
  }
  return analysis::prominentMinimum(t, w, rule);
}

}  // namespace

TEST_CASE("t_W is the minimum rule on the tilt's roughness rows, and a resumed tilt finds the same", "[protocol]") {
  // Tilts of 0.25 s (none ends by arrest), long enough for candidates to be judged, with a
  // checkpoint every 10 ms.
  Setup setup(IntegratorKind::Verlet);
  setup.protocol.tiltStartDeg = 12.0;
  setup.protocol.tiltMaxDeg = 20.0;
  setup.protocol.tiltDuration = 0.25;
  setup.protocol.minTiltDuration = 0.25;
  setup.protocol.checkpointInterval = 0.01;
  setup.observe.roughnessWindow = 0.0125;  // rows every 1.25 ms, as a run's
  Recorder whole;
  const RunResult full = setup.make().run(whole);
  REQUIRE(full.tilts.size() == 2);
  std::size_t found = 0;
  for (const TiltResult& t : full.tilts) {
    CAPTURE(t.tiltDeg);
    const auto& rows = whole.roughness.at(t.tiltDeg);
    REQUIRE(rows.size() == 200);  // 0.25 s / 1.25 ms
    REQUIRE(bits(t.minimumW) == bits(ruleOn(rows, 0, setup.observe.minimumRule)));
    REQUIRE(bits(t.minimumSurface) == bits(ruleOn(rows, 1, setup.observe.minimumRule)));
    REQUIRE(t.minimumW.judged > 0);
    found += t.minimumW.found + t.minimumSurface.found;
  }
  REQUIRE(found > 0);  // else the resume below could not tell a lost record
  // Resume from every checkpoint inside a tilt after which the tilt's minima lie before it:
  // only the rows kept in the checkpoint can give them.
  std::size_t resumed = 0;
  for (const auto& [ps, count] : whole.checkpoints) {
    if (ps.stage != Stage::InTilt) continue;
    const TiltResult& t = full.tilts[ps.completedTilts];
    const double tw = std::max(t.minimumW.found ? t.minimumW.time : 0.0, t.minimumSurface.found ? t.minimumSurface.time : 0.0);
    if (!(t.minimumW.found || t.minimumSurface.found) || ps.state.time < tw + 0.02) continue;
    CAPTURE(ps.completedTilts, ps.state.time);
    // the rows up to the checkpoint (the one at its time, if any, comes with the next advance)
    REQUIRE(ps.tilt.roughness.samples.size() + 1 >= std::size_t(std::llround(ps.state.time / 0.00125)));
    REQUIRE(ps.tilt.roughness.samples.back().time <= ps.state.time);
    Recorder rest;
    const RunResult again = setup.make().resume(ps, rest);
    REQUIRE(again.tilts.size() == full.tilts.size());
    for (std::size_t k = 0; k < full.tilts.size(); ++k) {
      REQUIRE(bits(again.tilts[k].minimumW) == bits(full.tilts[k].minimumW));
      REQUIRE(bits(again.tilts[k].minimumSurface) == bits(full.tilts[k].minimumSurface));
    }
    // and the rows after the checkpoint alone would not give them: the kept record counts
    const auto& after = rest.roughness.at(t.tiltDeg);
    REQUIRE(after.front().time > tw);
    if (t.minimumW.found) REQUIRE_FALSE(ruleOn(after, 0, setup.observe.minimumRule).time == t.minimumW.time);
    if (t.minimumSurface.found) REQUIRE_FALSE(ruleOn(after, 1, setup.observe.minimumRule).time == t.minimumSurface.time);
    ++resumed;
    break;  // one such resume per run is enough (each runs the rest of the protocol)
  }
  REQUIRE(resumed == 1);
}

TEST_CASE("The minimum rule's settings are validated with their keys", "[protocol]") {
  ObserveParams o;
  REQUIRE_NOTHROW(o.validate());
  o.minimumRule.skipTime = -1;
  REQUIRE_THROWS_WITH(o.validate(), Catch::Contains("observe.minimum_skip_time"));
  o = {};
  o.minimumRule.breathingWindow = 0;
  REQUIRE_THROWS_WITH(o.validate(), Catch::Contains("observe.minimum_breathing_window"));
  o = {};
  o.minimumRule.prominenceFactor = 0.5;
  REQUIRE_THROWS_WITH(o.validate(), Catch::Contains("observe.minimum_prominence_factor"));
  o = {};
  o.minimumRule.minBreathingMinima = 0;
  REQUIRE_THROWS_WITH(o.validate(), Catch::Contains("observe.minimum_breathing_count"));
}

TEST_CASE("A quench after a tilt that ended moving starts the next tilt from rest, and resumes bitwise", "[protocol]") {
  for (IntegratorKind kind : {IntegratorKind::Verlet, IntegratorKind::Arkode}) {
    CAPTURE(kind == IntegratorKind::Verlet ? "verlet" : "arkode");
    // Tilts of 0.03 s below the slide (none can end by arrest: min_time 0.01 s, and the
    // tilt step sets the pile ringing), so every tilt but the last is followed by a quench.
    Setup setup(kind);
    setup.protocol.tiltStartDeg = 4.0;
    setup.protocol.tiltMaxDeg = 16.0;
    Recorder plain;
    const RunResult without = setup.make().run(plain);
    REQUIRE(without.tilts.size() == 3);
    for (std::size_t k = 1; k < without.tilts.size(); ++k) {
      CAPTURE(k);
      REQUIRE_FALSE(without.tilts[k - 1].arrested);
      REQUIRE_FALSE(without.tilts[k].startedFromRest);  // the control: without a quench, never from rest
      REQUIRE(without.tilts[k].quenchBefore == 0.0);
    }
    setup.protocol.quenchTime = 0.5;
    Recorder whole;
    const RunResult with = setup.make().run(whole);
    REQUIRE(with.tilts.size() == 3);
    REQUIRE(with.tilts[0].quenchBefore == 0.0);
    REQUIRE_FALSE(with.tilts[0].arrested);
    for (std::size_t k = 1; k < with.tilts.size(); ++k) {
      CAPTURE(k, with.tilts[k - 1].arrested);
      if (with.tilts[k - 1].arrested) {  // a tilt that came to rest by itself needs no quench
        REQUIRE(with.tilts[k].quenchBefore == 0.0);
        continue;
      }
      // The drag (100 1/s) takes the ringing pile to the arrest energy in well under 0.5 s.
      REQUIRE(with.tilts[k].quenchBefore >= 2 * setup.protocol.arrestInterval);
      REQUIRE(with.tilts[k].quenchBefore < setup.protocol.quenchTime);
      REQUIRE(with.tilts[k].startedFromRest);
    }
    REQUIRE(with.tilts[1].startKineticEnergy < without.tilts[1].startKineticEnergy);
    // The first tilt is the same run until its end: the quench acts between tilts only.
    REQUIRE(with.tilts[0].duration == without.tilts[0].duration);
    REQUIRE(with.tilts[0].finalKineticEnergy == without.tilts[0].finalKineticEnergy);
    // Resume from a position inside a quench and from the stage end after it.
    std::vector<std::size_t> picks;
    for (std::size_t k = 0; k < whole.checkpoints.size(); ++k)
      if (whole.checkpoints[k].first.stage == Stage::Quench) {
        picks.push_back(k);
        if (k + 1 < whole.checkpoints.size()) picks.push_back(k + 1);
        break;
      }
    REQUIRE(picks.size() == 2);
    REQUIRE(whole.checkpoints[picks[1]].first.stage != Stage::InTilt);
    for (std::size_t k : picks) {
      const RunResult resumed = requireResumesBitwise(setup, whole, k);
      REQUIRE(resumed.tilts.size() == with.tilts.size());
      for (std::size_t t = 0; t < with.tilts.size(); ++t) REQUIRE(resumed.tilts[t].quenchBefore == with.tilts[t].quenchBefore);
    }
    // A quench checkpoint does not resume a run without a quench.
    ProtocolState inQuench = whole.checkpoints[picks[0]].first;
    setup.protocol.quenchTime = 0.0;
    Recorder refused;
    REQUIRE_THROWS_WITH(setup.make().resume(inQuench, refused), Catch::Contains("protocol.quench_time = 0"));
  }
}

TEST_CASE("A quench needs the settling drag and a time of at least 0", "[protocol]") {
  Setup setup(IntegratorKind::Verlet);
  setup.protocol.quenchTime = 0.1;
  setup.model.settlingDragRate = 0.0;
  REQUIRE_THROWS_WITH(setup.make(), Catch::Contains("protocol.quench_time > 0 needs model.settling_drag_rate > 0"));
  setup.protocol.quenchTime = -1.0;
  REQUIRE_THROWS_WITH(setup.protocol.validate(), Catch::Contains("protocol.quench_time"));
}
