#pragma once
/**
 * Histogram of surface-grain displacements s [m]: the D(s) of the paper, the number of
 * grains whose displacement falls in each bin.
 *
 * - Linear bins: [origin + k w, origin + (k+1) w), k = 0, 1, ...; the last bin holds the
 *   largest sample. docs/physics.md ("Observables", D(s)) fixes w = 1.6 r for model A and
 *   w = 2 r for model B (kBinWidthRadiiModelA, kBinWidthRadiiModelB in core/constants.hpp).
 *   Centres are the arithmetic mid-points.
 * - Logarithmic bins: edges e_k = e_0 10^(k/m) for m bins per decade, for tails spanning
 *   decades. Centres are the geometric mid-points sqrt(e_k e_(k+1)).
 * Samples below the first edge are not binned; underflow() counts them.
 *
 * density() turns counts into D per unit s, count / width [1/m], with the Poisson standard
 * error sqrt(max(count, 1)) / width (an empty bin is given the error of one count so that a
 * weighted fit never divides by zero). For linear bins this is D(s) divided by the constant
 * width, so exponents fitted to it are those of D(s).
 */
#include <cstddef>
#include <span>
#include <vector>

namespace grainpile::analysis {

/// One point of a sampled distribution: the value of D at s, with its standard error.
struct DistributionPoint {
  double s = 0.0;      ///< abscissa [m]
  double value = 0.0;  ///< D(s), in the caller's unit (density(): grains per metre)
  double error = 0.0;  ///< standard error of value, same unit; 0 means unknown
};

enum class BinSpacing { Linear, Logarithmic };

class Histogram {
 public:
  /**
   * Bins samples in linear bins of width binWidth starting at origin.
   * @param samples displacements [m], each finite and >= 0
   * @param binWidth bin width [m], > 0
   * @param origin lower edge of the first bin [m], finite; samples below it are underflow
   * @throws ConfigError on empty or non-finite input, a negative sample, binWidth <= 0, no
   *         sample at or above origin, or more than 10^7 bins
   */
  static Histogram linear(std::span<const double> samples, double binWidth,
                          double origin = 0.0);

  /**
   * Bins samples in logarithmic bins, binsPerDecade per factor of 10, from firstEdge up to
   * the first edge above the largest sample.
   * @param samples displacements [m], each finite and >= 0 (zeros are underflow)
   * @param firstEdge lower edge of the first bin [m], > 0
   * @param binsPerDecade bins per factor of 10, > 0
   * @throws ConfigError on empty or non-finite input, a negative sample, a parameter out of
   *         range, or no sample at or above firstEdge
   */
  static Histogram logarithmic(std::span<const double> samples, double firstEdge,
                               double binsPerDecade);

  BinSpacing spacing() const { return spacing_; }
  std::size_t binCount() const { return counts_.size(); }
  /// Bin edges [m], binCount() + 1 of them, increasing.
  const std::vector<double>& edges() const { return edges_; }
  /// Number of samples in each bin.
  const std::vector<std::size_t>& counts() const { return counts_; }
  /// Bin centres [m]: arithmetic (linear) or geometric (logarithmic) mid-points.
  std::vector<double> centres() const;
  /// Width of bin i [m].
  double width(std::size_t bin) const { return edges_.at(bin + 1) - edges_.at(bin); }
  /// Number of samples in the bins (underflow excluded).
  std::size_t total() const { return total_; }
  /// Number of samples below the first edge.
  std::size_t underflow() const { return underflow_; }
  /// One point per bin: centre, count / width [1/m], Poisson error (see file comment).
  std::vector<DistributionPoint> density() const;

 private:
  Histogram(BinSpacing spacing, std::vector<double> edges);
  void fill(std::span<const double> samples);

  BinSpacing spacing_;
  std::vector<double> edges_;
  std::vector<std::size_t> counts_;
  std::size_t total_ = 0;
  std::size_t underflow_ = 0;
};

}  // namespace grainpile::analysis
