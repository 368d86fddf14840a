#include "grainpile/core/params.hpp"

#include <cmath>

#include "grainpile/core/error.hpp"

namespace grainpile {

namespace {
bool finite(double v) { return std::isfinite(v); }
}  // namespace

void GrainParams::validate() const {
  requireParam(finite(radius) && radius > 0, "grain.radius", radius, "> 0 m");
  requireParam(finite(mass) && mass > 0, "grain.mass", mass, "> 0 kg");
}

void Exp6Params::validate() const {
  requireParam(finite(epsilon) && epsilon > 0, "model.epsilon", epsilon, "> 0 J");
  requireParam(finite(alpha) && alpha > 6, "model.alpha", alpha, "> 6");
}

void HertzParams::validate() const {
  requireParam(finite(normalStiffness) && normalStiffness > 0, "model.normal_stiffness",
               normalStiffness, "> 0 N/m^1.5");
  requireParam(finite(restitution) && restitution > 0 && restitution <= 1, "model.restitution",
               restitution, "in (0, 1]");
  requireParam(finite(referenceSpeed) && referenceSpeed >= 0, "model.reference_speed",
               referenceSpeed, ">= 0 m/s (0: sqrt(g sigma))");
}

void FrictionParams::validate() const {
  requireParam(finite(friction) && friction >= 0 && friction <= 1e6, "model.friction", friction, "in [0, 1e6]");
  requireParam(finite(tangentialStiffness) && tangentialStiffness > 0 && tangentialStiffness <= 100,
               "model.tangential_stiffness", tangentialStiffness, "in (0, 100]");
  requireParam(finite(tangentialDamping) && tangentialDamping >= 0 && tangentialDamping <= 10,
               "model.tangential_damping", tangentialDamping, "in [0, 10]");
}

void BaseParams::validate() const {
  requireParam(finite(cosineAmplitude) && cosineAmplitude >= 0, "base.amplitude",
               cosineAmplitude, ">= 0 J");
}

void ModelParams::validate() const {
  grain.validate();
  if (type == ModelType::A) exp6.validate();
  else hertz.validate();
  if (type == ModelType::C) friction.validate();
  base.validate();
  requireParam(finite(gravity) && gravity >= 0, "model.gravity", gravity, ">= 0 m/s^2");
  requireParam(finite(wallEta) && wallEta >= 0 && wallEta <= 1, "model.eta", wallEta, "in [0, 1]");
  requireParam(finite(wallSwitchSpeed) && wallSwitchSpeed >= 0, "model.wall_switch_speed",
               wallSwitchSpeed, ">= 0 m/s (0: the literal switch)");
  // The constant dashpot is calibrated at v_ref = sqrt(g sigma): without gravity there is
  // no such speed, so the configuration must give one.
  if (hertzian(type) && !hertz.tsujiDamping && hertz.restitution < 1 && gravity == 0)
    requireParam(hertz.referenceSpeed > 0, "model.reference_speed", hertz.referenceSpeed,
                 "> 0 m/s when model.gravity = 0 (v_ref = sqrt(g sigma) needs gravity)");
  requireParam(finite(settlingDragRate) && settlingDragRate >= 0, "model.settling_drag_rate",
               settlingDragRate, ">= 0 1/s");
  requireParam(finite(neighbourSkin) && neighbourSkin > 0 && neighbourSkin <= 1,
               "model.neighbour_skin", neighbourSkin, "in (0, 1] (fraction of sigma)");
  requireParam(finite(maxOverlapFraction) && maxOverlapFraction > 0 && maxOverlapFraction < 1,
               "model.max_overlap", maxOverlapFraction, "in (0, 1) (fraction of sigma)");
}

void PileParams::validate() const {
  requireParam(!layerCounts.empty(), "pile.layers", double(layerCounts.size()),
               "a list of at least 1 layer");
  for (int c : layerCounts)
    requireParam(c >= 3, "pile.layers", double(c), ">= 3 grains in every layer");
  requireParam(finite(boxWidthSigma) && (boxWidthSigma == 0 || (boxWidthSigma >= 3 && boxWidthSigma <= 1e6)),
               "pile.box_width", boxWidthSigma, "0 (the longest layer) or in [3, 1e6] sigma");
  requireParam(finite(spacingFactor) && spacingFactor >= 1 && spacingFactor <= 2,
               "pile.spacing_factor", spacingFactor, "in [1, 2]");
  requireParam(finite(displacementAmplitude) && displacementAmplitude >= 0,
               "pile.displacement_amplitude", displacementAmplitude, ">= 0 m");
  requireParam(finite(velocityAmplitude) && velocityAmplitude >= 0, "pile.velocity_amplitude",
               velocityAmplitude, ">= 0 m/s");
  requireParam(finite(vacancyFraction) && vacancyFraction >= 0 && vacancyFraction <= 0.5,
               "pile.vacancy_fraction", vacancyFraction, "in [0, 0.5]");
  requireParam(finite(sizeSpread) && sizeSpread >= 0 && sizeSpread <= 0.2, "pile.size_spread",
               sizeSpread, "in [0, 0.2]");
  requireParam(finite(maxInitialOverlap) && maxInitialOverlap >= 0 && maxInitialOverlap < 0.5,
               "pile.max_initial_overlap", maxInitialOverlap, "in [0, 0.5)");
}

}  // namespace grainpile
