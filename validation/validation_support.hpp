#pragma once
/**
 * What the validation cases share: the command line (--quick, --out DIR), the test problems
 * (perturbed lattice piles and a smooth compressed chain), one timed run of an integrator,
 * the error metric (largest position difference per grain, in units of sigma), log-log
 * slopes, and the table every case prints (one row per configuration) and writes as CSV.
 *
 * ARKODE tolerances in every case: atol_position = rtol x 1 mm and atol_velocity =
 * rtol x 1 m/s, so that rtol = 1e-6 is grainpile's default setting (1e-9 m, 1e-6 m/s).
 * The weights are w_i = 1 / (rtol |y_i| + atol_i): positions are measured from the box
 * corner, so for a pile of length L the position tolerance is about rtol L, not rtol sigma.
 */
#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "grainpile/core/params.hpp"
#include "grainpile/core/state.hpp"
#include "grainpile/integrate/arkode_integrator.hpp"
#include "grainpile/integrate/integrator.hpp"
#include "grainpile/model/pile.hpp"
#include "grainpile/model/system.hpp"
#include "grainpile/observe/observer.hpp"

namespace grainpile::validation {

constexpr double kSigma = 2e-3;  ///< grain diameter of every problem here [m]

/// Command line of a case: `<case> [--quick] [--out DIR]`.
struct Options {
  bool quick = false;
  std::string outDir;  ///< where CSV files go; empty: none written
  std::string only;    ///< run only the problems whose name contains this (empty: all)
};
/// Parses the options; prints usage and exits 0 on --help, 2 on anything unknown.
Options parseOptions(int argc, char** argv, const std::string& caseName);

/// Wall-clock seconds since construction.
class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

/// Model parameters of the cases.
ModelParams modelA(double eta);
ModelParams modelB(double restitution, bool tsuji = false);

/// One initial-value problem: a model, a pile with its initial state, a tilt and a duration.
struct Problem {
  std::string name;        ///< short label used in tables and CSV
  ModelParams model;
  model::Pile pile;
  double tiltDeg = 0.0;
  double duration = 0.0;   ///< [s]
  /// A System for this problem, tilted.
  std::unique_ptr<model::System> makeSystem() const;
};

/**
 * The lattice of the given layers (touching, on the immobile base row) with uniform random
 * velocities in [-v, v] per axis (seeded); spacingFactor > 1 starts the grains apart.
 */
model::Pile perturbedLattice(const std::vector<int>& layers, double velocityAmplitude,
                             std::uint64_t seed, double spacingFactor = 1.0);

/**
 * A smooth problem: n grains in one row along x, compressed to spacing (1 - compression)
 * sigma between the two side walls, high above the base, gravity off, with random x
 * velocities (seeded) small enough that no contact ever opens: the exp-6 or Hertz law is
 * then never evaluated near its onset, and every force is analytic along the trajectory.
 */
Problem compressedChain(const ModelParams& model, int grains, double compression,
                        double velocityAmplitude, std::uint64_t seed, double duration);

/// What one run did.
struct RunOutcome {
  State final;
  integrate::IntegratorStats work;
  double wallSeconds = 0.0;
  bool failed = false;
  std::string failure;  ///< the error message when failed
};

/// Advances a copy of initial to tEnd with a fresh integrator; a grainpile::Error is caught
/// and reported as failed.
RunOutcome run(integrate::Integrator& integrator, const model::System& system,
               const State& initial, double tEnd, observe::Observer* observer = nullptr);

/// ArkodeParams for a table at rtol, atol scaled as in the file comment; fixedStep > 0
/// switches the error control off.
integrate::ArkodeParams arkodeParams(const std::string& table, double rtol,
                                     double fixedStep = 0.0);

/// Largest distance between the positions of the same grain in a and b, in units of sigma.
double maxPositionDifference(const State& a, const State& b);

/// Least-squares slope of log y against log x (both > 0).
double logLogSlope(const std::vector<double>& x, const std::vector<double>& y);
/// Least-squares slope of y against x.
double linearSlope(const std::vector<double>& x, const std::vector<double>& y);

/// Number formatting for the tables: %.3g, or "-" for NaN.
std::string fmt(double value, int digits = 3);
std::string fmtInt(std::size_t value);

/**
 * The rows a case prints (to stdout, aligned, as soon as each is added) and writes as CSV.
 * The first columns of every case: problem, integrator, setting, metric, steps, rhs_evals,
 * wall_s; cases append their own.
 */
class Table {
 public:
  /// @param echo print the rows to stdout (false for long series that only go to CSV)
  Table(std::string title, std::vector<std::string> columns, bool echo = true);
  void add(std::vector<std::string> row);
  /// Writes <dir>/<file> when dir is not empty (creating dir).
  void writeCsv(const std::string& dir, const std::string& file) const;
  const std::vector<std::vector<std::string>>& rows() const { return rows_; }

 private:
  void printRow(const std::vector<std::string>& row) const;
  std::string title_;
  std::vector<std::string> columns_;
  std::vector<std::size_t> widths_;
  std::vector<std::vector<std::string>> rows_;
  bool echo_;
};

/// Prints "PASS: what" or "FAIL: what" and returns ok.
bool verdict(bool ok, const std::string& what);

/// Runs body, catching grainpile::Error / std::exception into "error: ..." and exit 1.
int guardedMain(const std::function<int()>& body);

}  // namespace grainpile::validation
