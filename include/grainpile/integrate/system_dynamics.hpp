#pragma once
/**
 * The grain model as an ODE for the integrators: d(pos)/dt = vel, d(vel)/dt = the
 * accelerations of a model::System as the force engine evaluates them (every phase of
 * Dynamics forwards to engine::ForceEngine), plus optional auxiliary components supplied by
 * a callback (e.g. a filtered roughness carried as an extra ODE variable).
 * Model C's own components (System::modelAuxCount(): angles, spins, the contact table) come
 * first among the auxiliary ones; the callback's follow them: it is handed the rates from
 * that point (auxDot[0] is the first of its own).
 */
#include <functional>
#include <memory>

#include "grainpile/engine/force_engine.hpp"
#include "grainpile/integrate/dynamics.hpp"

namespace grainpile::integrate {

class SystemDynamics final : public Dynamics {
 public:
  using AuxRates = std::function<void(double t, const double* y, double* auxDot)>;
  /// Evaluates through engine (shared, e.g. with the energies of the same run); the engine
  /// must outlive this.
  explicit SystemDynamics(engine::ForceEngine& engine, std::size_t auxCount = 0,
                          AuxRates auxRates = {})
      : engine_(engine), auxCount_(auxCount), auxRates_(std::move(auxRates)) {}
  /// Evaluates through an engine of its own for system (which must outlive this).
  explicit SystemDynamics(const model::System& system, std::size_t auxCount = 0,
                          AuxRates auxRates = {})
      : own_(std::make_unique<engine::ForceEngine>(system)),
        engine_(*own_),
        auxCount_(auxCount),
        auxRates_(std::move(auxRates)) {}

  std::size_t grainCount() const override { return engine_.grainCount(); }
  std::size_t auxCount() const override { return engine_.system().modelAuxCount() + auxCount_; }
  bool needsCheck(const double* y, std::size_t lo, std::size_t hi) const override {
    return engine_.needsCheck(y, lo, hi);
  }
  void prepare(double t, const double* y, bool check) const override { engine_.prepare(t, y, check); }
  unsigned pairForces(const double* y, std::size_t lo, std::size_t hi) const override {
    return engine_.pairForces(y, lo, hi);
  }
  unsigned rangeAccelerations(double, const double* y, std::size_t lo, std::size_t hi,
                              double* acc) const override {
    return engine_.accelerations(y, lo, hi, acc);
  }
  void raiseFaults(double t, const double* y, const double* acc, unsigned faults) const override {
    engine_.raise(t, y, acc, faults);
  }
  void split(std::vector<GrainRange> (&parts)[2]) const override {
    parts[0] = engine_.part(0);
    parts[1] = engine_.part(1);
  }
  void auxRates(double t, const double* y, double* auxDot) const override {
    const std::size_t model = engine_.system().modelAuxCount();
    if (model > 0) engine_.modelRates(t, y, auxDot);
    if (auxRates_) auxRates_(t, y, auxDot + model);
  }
  void auxTolerances(double atolPosition, double atolVelocity, double* atol) const override;
  bool updatesBetweenSteps() const override { return engine_.system().frictional(); }
  void betweenSteps(double t, double* y) const override { engine_.updateContacts(t, y); }
  std::pair<std::size_t, std::size_t> heldComponents() const override;
  bool velocityDependent() const override { return engine_.system().velocityDependent(); }
  const model::System& system() const { return engine_.system(); }
  engine::ForceEngine& engine() const { return engine_; }

 private:
  std::unique_ptr<engine::ForceEngine> own_;
  engine::ForceEngine& engine_;
  std::size_t auxCount_;
  AuxRates auxRates_;
};

}  // namespace grainpile::integrate
