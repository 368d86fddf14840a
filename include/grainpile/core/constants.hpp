#pragma once
/**
 * Constants that more than one part of grainpile uses, each defined once here.
 */

namespace grainpile {

/// Standard gravity [m/s^2]: the default of model.gravity (docs/physics.md "The pile").
inline constexpr double kStandardGravity = 9.81;

/// The paper's D(s) bin widths, in grain radii r: 1.6 r for model A (Fig. 1), 2 r for
/// model B (Fig. 3).
inline constexpr double kBinWidthRadiiModelA = 1.6;
inline constexpr double kBinWidthRadiiModelB = 2.0;

}  // namespace grainpile
