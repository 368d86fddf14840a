#pragma once
/**
 * The grain model as an ODE for the integrators: d(pos)/dt = vel, d(vel)/dt = the System's
 * accelerations, plus optional auxiliary components supplied by a callback (e.g. a filtered
 * roughness carried as an extra ODE variable).
 */
#include <functional>

#include "grainpile/integrate/dynamics.hpp"
#include "grainpile/model/system.hpp"

namespace grainpile::integrate {

class SystemDynamics final : public Dynamics {
 public:
  using AuxRates = std::function<void(double t, const double* y, double* auxDot)>;
  explicit SystemDynamics(const model::System& system, std::size_t auxCount = 0,
                          AuxRates auxRates = {})
      : system_(system), auxCount_(auxCount), auxRates_(std::move(auxRates)) {}

  std::size_t grainCount() const override { return system_.grainCount(); }
  std::size_t auxCount() const override { return auxCount_; }
  void accelerations(double t, const double* y, double* acc) const override {
    system_.accelerations(t, y, acc);
  }
  bool accelerationsSplit(double t, double* y, double* acc, const GrainWork& work) const override {
    return system_.accelerationsSplit(t, y, acc, work);
  }
  void auxRates(double t, const double* y, double* auxDot) const override {
    if (auxRates_) auxRates_(t, y, auxDot);
  }
  bool velocityDependent() const override { return system_.velocityDependent(); }
  const model::System& system() const { return system_; }

 private:
  const model::System& system_;
  std::size_t auxCount_;
  AuxRates auxRates_;
};

}  // namespace grainpile::integrate
