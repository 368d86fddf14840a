#include "validation_support.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>

#include "grainpile/core/error.hpp"
#include "grainpile/integrate/system_dynamics.hpp"

namespace grainpile::validation {

Options parseOptions(int argc, char** argv, const std::string& caseName) {
  Options options;
  const std::string usage = "usage: " + caseName +
                            " [--quick] [--out DIR] [--only TEXT]\n"
                            "  --quick      the ctest subset (small problems, seconds)\n"
                            "  --out DIR    write the case's CSV files into DIR\n"
                            "  --only TEXT  only the problems whose name contains TEXT (cases that have several)\n";
  for (int k = 1; k < argc; ++k) {
    const std::string arg = argv[k];
    if (arg == "--quick") {
      options.quick = true;
    } else if (arg == "--out" && k + 1 < argc) {
      options.outDir = argv[++k];
    } else if (arg == "--only" && k + 1 < argc) {
      options.only = argv[++k];
    } else if (arg == "--help" || arg == "-h") {
      std::cout << usage;
      std::exit(0);
    } else {
      std::cerr << "error: unknown argument " << arg << "\n" << usage;
      std::exit(2);
    }
  }
  return options;
}

ModelParams modelA(double eta) {
  ModelParams p;
  p.type = ModelType::A;
  p.wallEta = eta;
  return p;
}

ModelParams modelB(double restitution, bool tsuji) {
  ModelParams p;
  p.type = ModelType::B;
  p.wallEta = 0.0;
  p.hertz.restitution = restitution;
  p.hertz.tsujiDamping = tsuji;
  return p;
}

std::unique_ptr<model::System> Problem::makeSystem() const {
  auto system = std::make_unique<model::System>(model, pile);
  system->setTilt(tiltDeg * M_PI / 180.0);
  return system;
}

model::Pile perturbedLattice(const std::vector<int>& layers, double velocityAmplitude,
                             std::uint64_t seed, double spacingFactor) {
  PileParams p;
  p.layerCounts = layers;
  p.velocityAmplitude = velocityAmplitude;
  p.spacingFactor = spacingFactor;
  p.seed = seed;
  return model::buildPile(p, GrainParams{});
}

Problem compressedChain(const ModelParams& model, int grains, double compression,
                        double velocityAmplitude, std::uint64_t seed, double duration) {
  const GrainParams grain;
  const double spacing = (1.0 - compression) * 2 * grain.radius;
  const std::size_t n = std::size_t(grains);
  State s(n);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(-velocityAmplitude, velocityAmplitude);
  for (std::size_t i = 0; i < n; ++i) {
    s.posX()[long(i)] = (double(i) + 0.5) * spacing;
    s.posY()[long(i)] = 10 * kSigma;  // far above the base row (contact below sigma)
    s.velX()[long(i)] = uniform(rng);
  }
  Problem problem;
  problem.model = model;
  problem.model.gravity = 0.0;
  // Without gravity the dashpot's calibration speed must be given: sqrt(g sigma) at standard g.
  if (problem.model.hertz.referenceSpeed == 0)
    problem.model.hertz.referenceSpeed = std::sqrt(kStandardGravity * 2 * problem.model.grain.radius);
  problem.pile = model::makePile(double(n) * spacing, grain, std::vector<double>(n, grain.radius),
                                 std::vector<double>(n, grain.mass), s, 2 * compression);
  problem.duration = duration;
  return problem;
}

RunOutcome run(integrate::Integrator& integrator, const model::System& system,
               const State& initial, double tEnd, observe::Observer* observer) {
  integrate::SystemDynamics dynamics(system);
  RunOutcome out;
  out.final = system.withModelComponents(initial);
  const Stopwatch watch;
  // The error is measured at tEnd: ARKODE lands its last step there rather than handing
  // out its dense output (Integrator::landAt); Verlet interpolates either way.
  integrator.landAt(tEnd);
  try {
    integrator.advance(dynamics, out.final, tEnd, nullptr, observer);
  } catch (const Error& e) {
    out.failed = true;
    out.failure = e.what();
  }
  out.wallSeconds = watch.seconds();
  out.work = integrator.stats();
  return out;
}


integrate::ArkodeParams arkodeParams(const std::string& table, double rtol, double fixedStep) {
  integrate::ArkodeParams p;
  p.table = table;
  p.relativeTolerance = rtol;
  p.absoluteTolerancePosition = rtol * 1e-3;  // rtol x 1 mm
  p.absoluteToleranceVelocity = rtol * 1.0;   // rtol x 1 m/s
  p.fixedStep = fixedStep;
  p.maxStep = std::max(p.maxStep, fixedStep);  // fixed-step sweeps may pass the default cap
  return p;
}

double maxPositionDifference(const State& a, const State& b) {
  double worst = 0.0;
  for (long i = 0; i < long(a.grainCount); ++i) {
    const double d = std::hypot(a.posX()[i] - b.posX()[i], a.posY()[i] - b.posY()[i]);
    worst = std::max(worst, d);
  }
  return worst / kSigma;
}

double linearSlope(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = double(x.size());
  double mx = 0, my = 0;
  for (std::size_t k = 0; k < x.size(); ++k) mx += x[k], my += y[k];
  mx /= n;
  my /= n;
  double sxy = 0, sxx = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    sxy += (x[k] - mx) * (y[k] - my);
    sxx += (x[k] - mx) * (x[k] - mx);
  }
  return sxy / sxx;
}

double logLogSlope(const std::vector<double>& x, const std::vector<double>& y) {
  std::vector<double> lx, ly;
  for (std::size_t k = 0; k < x.size(); ++k) {
    lx.push_back(std::log(x[k]));
    ly.push_back(std::log(y[k]));
  }
  return linearSlope(lx, ly);
}

std::string fmt(double value, int digits) {
  if (std::isnan(value)) return "-";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*g", digits, value);
  return buffer;
}

std::string fmtInt(std::size_t value) { return std::to_string(value); }

Table::Table(std::string title, std::vector<std::string> columns, bool echo)
    : title_(std::move(title)), columns_(std::move(columns)), echo_(echo) {
  // Rows are printed as they come, so widths are fixed from the header: the first column
  // (the problem) is wide, the others fit a number.
  for (const std::string& c : columns_)
    widths_.push_back(std::max<std::size_t>(c.size(), widths_.empty() ? 20 : 10));
  if (!echo_) return;
  std::cout << "\n" << title_ << "\n";
  printRow(columns_);
}

void Table::printRow(const std::vector<std::string>& row) const {
  std::ostringstream line;
  for (std::size_t k = 0; k < row.size(); ++k) {
    const std::size_t w = k < widths_.size() ? widths_[k] : 9;
    line << row[k];
    if (k + 1 < row.size()) line << std::string(row[k].size() < w ? w - row[k].size() + 2 : 2, ' ');
  }
  std::cout << line.str() << std::endl;
}

void Table::add(std::vector<std::string> row) {
  row.resize(columns_.size());
  if (echo_) printRow(row);
  rows_.push_back(std::move(row));
}

void Table::writeCsv(const std::string& dir, const std::string& file) const {
  if (dir.empty()) return;
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/" + file;
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw Error("cannot write " + tmp);
    out << "# " << title_ << "\n";
    for (std::size_t k = 0; k < columns_.size(); ++k) out << (k ? "," : "") << columns_[k];
    out << "\n";
    for (const auto& row : rows_) {
      for (std::size_t k = 0; k < row.size(); ++k) out << (k ? "," : "") << row[k];
      out << "\n";
    }
  }
  std::filesystem::rename(tmp, path);  // complete files only: run_all.sh resumes on them
  std::cout << "wrote " << path << "\n";
}

bool verdict(bool ok, const std::string& what) {
  std::cout << (ok ? "PASS: " : "FAIL: ") << what << std::endl;
  return ok;
}

int guardedMain(const std::function<int()>& body) {
  try {
    return body();
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace grainpile::validation
