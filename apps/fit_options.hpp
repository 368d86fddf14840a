#pragma once
/**
 * The options of `grainpile fit` (addFitCommand), shared by its input, methods and report.
 */
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

namespace grainpile::app::fit {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct FitArguments {
  std::string input;
  std::string method = "all";
  std::optional<double> tilt;      ///< [deg]
  std::optional<double> time;      ///< [s]
  std::string column;
  std::optional<double> binWidth;  ///< [m]
  std::optional<double> logBins;   ///< bins per decade
  std::optional<double> sMin;      ///< [m]
  std::optional<double> sMax;      ///< [m]
  double minS = 2e-6;              ///< [m]
  std::size_t minTail = 10;
  std::size_t bootstrap = 100;
  std::size_t maxCandidates = 0;  ///< 0: every distinct sample is an s_min candidate
  bool discrete = false;          ///< integer samples k >= 1: the discrete MLE
  std::uint64_t seed = 1;
  bool json = false;
  bool spread = false;
};

/// value with `precision` significant digits; "-" for NaN.
std::string formatNumber(double value, int precision = 6);

}  // namespace grainpile::app::fit
