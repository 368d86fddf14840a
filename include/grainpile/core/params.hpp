#pragma once
/**
 * Validated physical parameters, in SI units. Physics code receives these structs; strings
 * are parsed only in apps/. Each struct has validate(), which throws ConfigError naming the
 * configuration key (as written in the TOML configuration), the value and the allowed range.
 * Defaults are the paper's values as pinned down in docs/physics.md. These initialisers are the
 * only place the defaults are written: the configuration reads its defaults from them.
 */
#include <cstdint>
#include <string>
#include <vector>

#include "grainpile/core/constants.hpp"

namespace grainpile {

enum class ModelType { A, B, C };

/// Models B and C share the Hertz normal law (C adds friction and rotation).
inline bool hertzian(ModelType t) { return t != ModelType::A; }
/// The configuration's word for a model type: "A", "B" or "C".
inline const char* modelName(ModelType t) { return t == ModelType::A ? "A" : t == ModelType::B ? "B" : "C"; }
enum class BaseType { ImmobileRow, Cosine };

/// Grain size and mass.
struct GrainParams {
  double radius = 1e-3;  ///< r [m]; sigma = 2 r
  double mass = 4.4e-4;  ///< m [kg]
  void validate() const;
};

/// How model A's pair law is evaluated (docs/physics.md "How the pair law is evaluated").
enum class PairEvaluation {
  Table,  ///< piecewise polynomials fitted at construction (relative error < 1e-12)
  Exact   ///< exp() and powers per pair
};

/// Model A: truncated, shifted exp-6 pair law (docs/physics.md "Model A").
struct Exp6Params {
  double epsilon = 2.9697e-4;  ///< eps [J]
  double alpha = 55.0;         ///< steepness, dimensionless, > 6
  PairEvaluation evaluation = PairEvaluation::Table;
  void validate() const;
};

/// Model B: Hertz normal force k_n delta^{3/2} with normal damping (docs/physics.md "Model B").
struct HertzParams {
  double normalStiffness = 1e6;  ///< k_n [N/m^{3/2}]
  double restitution = 0.75;     ///< e in (0, 1]; 1 switches grain-grain damping off
  /// v_ref: relative normal speed of the calibration collision [m/s]; 0 means sqrt(g sigma)
  double referenceSpeed = 0.0;
  bool tsujiDamping = false;  ///< damping ~ delta^{1/4}: e independent of speed
  void validate() const;
};

/// Model C: Cundall-Strack tangential spring, dashpot and Coulomb limit, with rotation
/// (docs/physics.md "Model C").
struct FrictionParams {
  double friction = 0.3;  ///< mu: the tangential force is at most mu F_n, >= 0
  /// kappa: k_t = kappa dF_n/d(delta), the tangential spring on the normal law's contact
  /// stiffness at the current overlap [N/m]; 2/7 by default, in (0, 100]
  double tangentialStiffness = 2.0 / 7.0;
  /// zeta_t: c_t = 2 zeta_t sqrt(k_t m_c / 3), the fraction of critical damping of the
  /// tangential spring on the contact's tangential mass m_c / 3, in [0, 10]
  double tangentialDamping = 0.5;
  void validate() const;
};

/// The corrugated base.
struct BaseParams {
  BaseType type = BaseType::ImmobileRow;
  /// V0 of the analytic V0 (1 - cos(2 pi x / sigma)) substrate [J]. The default gives the
  /// same barrier 2 V0 as lifting a grain out of an immobile-row pocket, m g (1 - sqrt(3)/2) sigma.
  double cosineAmplitude = 5.8e-7;
  void validate() const;
};

/// Everything the force law needs.
struct ModelParams {
  ModelType type = ModelType::A;
  GrainParams grain;
  Exp6Params exp6;
  HertzParams hertz;
  FrictionParams friction;  ///< model C only
  BaseParams base;
  double gravity = kStandardGravity;  ///< g [m/s^2]
  /// eta: fraction of the normal kinetic energy a grain loses in a side-wall collision,
  /// in [0, 1]. This is model A's default; the configuration's default for model B is 0 (off).
  double wallEta = 0.95;
  /// u_s: the speed away from the wall over which the (1 - eta) factor turns on [m/s], >= 0;
  /// 0 is the literal switch at v_n = 0 (docs/physics.md "Walls").
  double wallSwitchSpeed = 4e-3;
  /// Global viscous drag rate during settling [1/s], >= 0 (0: none). Never during tilts.
  double settlingDragRate = 0.0;
  /// Neighbour-list skin as a fraction of sigma, in (0, 1].
  double neighbourSkin = 0.2;
  /// Model B: an overlap beyond this fraction of sigma is a blow-up, in (0, 1).
  double maxOverlapFraction = 0.2;
  void validate() const;
};

/// The pile's preparation (docs/physics.md "Preparation").
struct PileParams {
  /// Grains per mobile layer, from the bottom, as the perfect lattice (spacing sigma) holds
  /// them; a wider lattice constant holds as many of them as fit the box.
  std::vector<int> layerCounts = {300, 298, 300, 298};
  /// Box width L / sigma, independent of the spacing and the size spread; 0: the longest layer
  /// of layerCounts (the paper's row of 300 grains by default). 0 or in [3, 1e6].
  double boxWidthSigma = 0.0;
  double spacingFactor = 1.0;          ///< lattice constant a = sigma spacingFactor (1 + sizeSpread), >= 1
  double displacementAmplitude = 0.0;  ///< uniform random displacement per axis, [-a, a] [m]
  double velocityAmplitude = 0.0;      ///< uniform random velocity per axis [m/s]
  double vacancyFraction = 0.0;        ///< fraction of grains removed at random, in [0, 0.5]
  double sizeSpread = 0.0;  ///< radii uniform in r (1 +- spread), in [0, 0.2]; mass ~ r^2
  /// Largest initial overlap allowed, as a fraction of the pair's contact distance.
  double maxInitialOverlap = 0.01;
  /// Grain numbering: layer by layer from the bottom, each along x (the lattice's own), or
  /// along x across the layers (integrator.threads = 2 then splits the grains into two index
  /// ranges). The same pile either way; a run's numbers differ in the last bits, and so its
  /// trajectory beyond the first fractions of a second.
  bool orderAlongX = false;
  std::uint64_t seed = 1;  ///< seeds every random choice of the preparation
  void validate() const;
};

}  // namespace grainpile
