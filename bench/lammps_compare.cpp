/**
 * grainpile_lammps_compare: the grainpile side of bench/compare_lammps.sh.
 *
 *   grainpile_lammps_compare prepare A|B paper|wide DIR    write LAMMPS data and inputs
 *   grainpile_lammps_compare check   A|B paper|wide DIR DUMP
 *                                    compare grainpile's forces with a LAMMPS force dump
 *   grainpile_lammps_compare run     A|B paper|wide STEPS  time grainpile's Verlet
 *
 * The configuration: the settled bench pile (bench_fixture.hpp, 15 degrees) moved kMargin
 * diameters away from both side walls (the box widened by 2 kMargin sigma; a whole number
 * of diameters, so the base row stays registered under the pile). No grain touches a wall,
 * so neither code computes a wall force and LAMMPS needs no wall model. The immobile base
 * row is, in LAMMPS, atoms of type 2 in group "frozen" (not integrated; base-base pairs
 * excluded from the neighbour list; model B: fix freeze, which makes pair granular use
 * m_eff = m_i for grain-base contacts, as grainpile does).
 *
 * Law mapping (units si):
 *   Model A, exp-6 with V(sigma) = 0: pair_style buck with
 *     A = eps/(1 - 6/alpha) (6/alpha) e^alpha,  rho = sigma/alpha,  C = eps/(1 - 6/alpha) sigma^6,
 *     cutoff sigma and pair_modify shift yes (E_buck(sigma) = -eps, so the shift adds eps):
 *     A e^{-d/rho} - C/d^6 = eps/(1 - 6/alpha) [(6/alpha) e^{alpha(1 - d/sigma)} - (sigma/d)^6].
 *     Or pair_style table, our energy and force tabulated at kTablePoints points in r.
 *   Model B, F = max(0, k_n delta^{3/2} - gamma_n m_eff v_n): pair_style granular with
 *     hertz: F_ne = k_N a delta, a = sqrt(R_eff delta), R_eff = R_i R_j / (R_i + R_j), so
 *     k_N = k_n / sqrt(R_eff) (= k_n / sqrt(r/2) for equal radii r, base grains included);
 *     damping mass_velocity: F_nd = -eta_n0 m_eff v_n, so eta_n0 = gamma_n;
 *     tangential linear_nohistory 0 0 (no tangential force); limit_damping (the clamp at 0).
 * The data file lists grain i of grainpile as atom i + 1 (type 1), base grain j as atom
 * N + 1 + j (type 2).
 */
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>

#include "bench_fixture.hpp"

using namespace grainpile;

namespace {

constexpr int kMargin = 10;  // diameters between the pile and each wall
constexpr int kTablePoints = 200000;
constexpr double kCheckVelocity = 0.05;  // [m/s] random velocities of the force check (B)

struct Setup {
  ModelParams params;
  model::Pile pile;  ///< widened box; pile.initial: settled state moved by the margin
  State check;       ///< the same positions with random velocities (force check)
};

Setup makeSetup(ModelType type, bench::PileSize size) {
  const bench::SettledPile& sp = bench::settledPile(type, size);
  Setup s;
  s.params = sp.params;
  const double sigma = 2 * sp.params.grain.radius;
  State moved = sp.settled;
  for (long i = 0; i < long(moved.grainCount); ++i) moved.posX()[i] += kMargin * sigma;
  s.pile = model::makePile(sp.pile.boxWidth + 2 * kMargin * sigma, sp.params.grain, sp.pile.radius,
                           sp.pile.mass, moved, 0.2);
  s.check = moved;
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (long i = 0; i < long(moved.grainCount); ++i) {
    s.check.velX()[i] = kCheckVelocity * unit(rng);
    s.check.velY()[i] = kCheckVelocity * unit(rng);
  }
  return s;
}

std::unique_ptr<model::System> makeSystem(const Setup& s, double gravity) {
  ModelParams p = s.params;
  // Model B's dashpot is calibrated at v_ref = sqrt(g sigma) by default: keep the run's
  // v_ref when the check switches gravity off, so that both compute the same law.
  if (p.hertz.referenceSpeed <= 0) p.hertz.referenceSpeed = std::sqrt(p.gravity * 2 * p.grain.radius);
  p.gravity = gravity;
  auto sys = std::make_unique<model::System>(p, s.pile);
  sys->setTilt(bench::kSettleTiltDeg * M_PI / 180.0);
  sys->setDragRate(0.0);
  return sys;
}

void writeData(const std::string& path, const Setup& s, const State& state, bool sphere) {
  const std::size_t n = state.grainCount;
  const std::size_t nb = s.pile.baseX.size();
  const double sigma = 2 * s.params.grain.radius;
  double yMax = 0;
  for (long i = 0; i < long(n); ++i) yMax = std::max(yMax, state.posY()[i]);
  std::ofstream out(path);
  out.precision(17);
  out << "grainpile settled pile, " << n << " grains + " << nb << " base grains\n\n";
  out << n + nb << " atoms\n2 atom types\n\n";
  out << -2 * sigma << " " << s.pile.boxWidth + 2 * sigma << " xlo xhi\n";
  out << -2 * sigma << " " << yMax + 20 * sigma << " ylo yhi\n";
  out << -0.5 * sigma << " " << 0.5 * sigma << " zlo zhi\n\n";
  if (!sphere) out << "Masses\n\n1 " << s.params.grain.mass << "\n2 " << s.params.grain.mass << "\n\n";
  out << "Atoms # " << (sphere ? "sphere" : "atomic") << "\n\n";
  // sphere: id type diameter density x y z (mass is set per atom in the input script)
  for (std::size_t i = 0; i < n; ++i) {
    out << i + 1 << " 1 ";
    if (sphere) out << 2 * s.pile.radius[i] << " 1000 ";
    out << state.posX()[long(i)] << " " << state.posY()[long(i)] << " 0\n";
  }
  for (std::size_t j = 0; j < nb; ++j) {
    out << n + 1 + j << " 2 ";
    if (sphere) out << sigma << " 1000 ";
    out << s.pile.baseX[j] << " 0 0\n";
  }
  out << "\nVelocities\n\n";
  for (std::size_t i = 0; i < n; ++i) {
    out << i + 1 << " " << state.velX()[long(i)] << " " << state.velY()[long(i)] << " 0";
    out << (sphere ? " 0 0 0\n" : "\n");
  }
  for (std::size_t j = 0; j < nb; ++j) out << n + 1 + j << " 0 0 0" << (sphere ? " 0 0 0\n" : "\n");
}

void writeTable(const std::string& path, const model::Exp6Law& law, double sigma, double core) {
  std::ofstream out(path);
  out.precision(17);
  out << "# grainpile exp-6 (model A), energy [J] and force [N] against r [m]\n\nEXP6\n";
  const double lo = core * sigma, hi = sigma;
  out << "N " << kTablePoints << " R " << lo << " " << hi << "\n\n";
  for (int k = 0; k < kTablePoints; ++k) {
    const double r = lo + (hi - lo) * double(k) / double(kTablePoints - 1);
    const double e = r < sigma ? law.energy(r, sigma) : 0.0;
    const double f = r < sigma ? law.force(r, sigma, 0.0, 0.0) : 0.0;
    out << k + 1 << " " << r << " " << e << " " << f << "\n";
  }
}

/// The LAMMPS input: `check` writes forces (no gravity) after run 0, else a timed run.
std::string lammpsInput(const Setup& s, const model::System& sys, const std::string& style,
                        const std::string& data, bool check) {
  const ModelParams& p = s.params;
  const double sigma = 2 * p.grain.radius;
  const double skin = p.neighbourSkin * sigma;
  std::ostringstream in;
  in.precision(17);
  const bool sphere = p.type == ModelType::B;
  in << "# generated by grainpile_lammps_compare: model " << grainpile::modelName(p.type) << ", " << style
     << (check ? ", force check" : ", timed run") << "\n";
  in << "units si\ndimension 2\nboundary f f p\natom_style " << (sphere ? "sphere" : "atomic")
     << "\natom_modify map array\n";
  in << "read_data " << data << "\n";
  in << "group mobile type 1\ngroup frozen type 2\n";
  if (sphere) in << "set type 1 mass " << p.grain.mass << "\nset type 2 mass " << p.grain.mass << "\n";
  if (p.type == ModelType::A) {
    const double eps = p.exp6.epsilon, alpha = p.exp6.alpha;
    const double pre = eps / (1 - 6 / alpha);
    if (style == "buck") {
      in << "pair_style buck " << sigma << "\n";
      in << "pair_coeff * * " << pre * 6 / alpha * std::exp(alpha) << " " << sigma / alpha << " "
         << pre * std::pow(sigma, 6) << "\n";
      in << "pair_modify shift yes\n";
    } else {
      in << "pair_style table linear " << kTablePoints << "\n";
      in << "pair_coeff * * exp6.table EXP6 " << sigma << "\n";
    }
  } else {
    const double rEff = 0.5 * p.grain.radius;  // R_i R_j / (R_i + R_j), equal radii
    in << "comm_modify vel yes\n";
    in << "pair_style granular\n";
    in << "pair_coeff * * hertz " << p.hertz.normalStiffness / std::sqrt(rEff) << " "
       << sys.dampingRate()
       << " damping mass_velocity tangential linear_nohistory 0.0 0.0 limit_damping\n";
    in << "fix freeze frozen freeze\n";
  }
  in << "neighbor " << skin << " bin\n";
  in << "neigh_modify delay 0 every 1 check yes exclude type 2 2\n";
  in << "timestep 1e-7\n";
  if (check) {
    in << "run 0\n";
    in << "write_dump mobile custom forces.dump id fx fy modify sort id format float %.17g\n";
  } else {
    const double th = bench::kSettleTiltDeg * M_PI / 180.0;
    in << "fix nve mobile nve\n";
    in << "fix gravity mobile gravity " << p.gravity << " vector " << std::sin(th) << " "
       << -std::cos(th) << " 0\n";
    in << "fix 2d all enforce2d\n";
    in << "thermo 0\n";
    in << "run ${steps}\n";
  }
  return in.str();
}

int prepare(ModelType type, bench::PileSize size, const std::string& dir) {
  const Setup s = makeSetup(type, size);
  auto sys = makeSystem(s, s.params.gravity);
  const bool sphere = type == ModelType::B;
  writeData(dir + "/pile.data", s, s.pile.initial, sphere);
  writeData(dir + "/pile_check.data", s, s.check, sphere);
  std::vector<std::string> styles;
  if (type == ModelType::A) {
    const model::Exp6Law law(s.params.exp6.epsilon, s.params.exp6.alpha);
    writeTable(dir + "/exp6.table", law, 2 * s.params.grain.radius, 0.75);
    styles = {"buck", "table"};
  } else {
    styles = {"granular"};
  }
  for (const std::string& style : styles) {
    std::ofstream(dir + "/in.check." + style) << lammpsInput(s, *sys, style, "pile_check.data", true);
    std::ofstream(dir + "/in.run." + style) << lammpsInput(s, *sys, style, "pile.data", false);
  }
  std::printf("%zu\n", s.pile.grainCount());
  return 0;
}

int check(ModelType type, bench::PileSize size, const std::string& dump) {
  const Setup s = makeSetup(type, size);
  auto sys = makeSystem(s, 0.0);  // contact forces only
  const std::size_t n = sys->grainCount();
  std::vector<double> acc(2 * n);
  engine::ForceEngine(*sys).accelerations(0.0, s.check.data(), acc.data());
  std::ifstream in(dump);
  if (!in) {
    std::fprintf(stderr, "cannot read %s\n", dump.c_str());
    return 1;
  }
  std::string line;
  while (std::getline(in, line) && line.rfind("ITEM: ATOMS", 0) != 0) {
  }
  std::vector<double> fl(2 * n, std::nan(""));
  std::size_t read = 0;
  long id;
  double fx, fy;
  while (in >> id >> fx >> fy) {
    if (id < 1 || std::size_t(id) > n) continue;
    fl[std::size_t(id - 1)] = fx;
    fl[n + std::size_t(id - 1)] = fy;
    ++read;
  }
  if (read != n) {
    std::fprintf(stderr, "dump has %zu of %zu grains\n", read, n);
    return 1;
  }
  double fMax = 0, diffMax = 0, relMax = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double gx = acc[i] * sys->mass()[i], gy = acc[n + i] * sys->mass()[i];
    fMax = std::max(fMax, std::hypot(gx, gy));
  }
  std::size_t compared = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double gx = acc[i] * sys->mass()[i], gy = acc[n + i] * sys->mass()[i];
    const double f = std::hypot(gx, gy);
    const double d = std::hypot(gx - fl[i], gy - fl[n + i]);
    diffMax = std::max(diffMax, d);
    if (f > 1e-6 * fMax) {
      relMax = std::max(relMax, d / f);
      ++compared;
    }
  }
  // max over grains of |dF|/|F| (grains with |F| > 1e-6 max |F|), max |dF| / max |F|,
  // grains compared, max |F| [N]
  std::printf("%.3e %.3e %zu %.4e\n", relMax, diffMax / fMax, compared, fMax);
  return 0;
}

/// CPU time of the process [s].
double cpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

/// Prints: wall seconds, CPU seconds, steps, grains.
int run(ModelType type, bench::PileSize size, long steps) {
  const Setup s = makeSetup(type, size);
  auto sys = makeSystem(s, s.params.gravity);
  integrate::SystemDynamics dyn(*sys);
  const double dt = 1e-7;
  integrate::VerletIntegrator verlet({dt});
  State st = s.pile.initial;
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = cpuSeconds();
  const auto r = verlet.advance(dyn, st, double(steps) * dt, nullptr, nullptr);
  const double cpu = cpuSeconds() - c0;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%.6f %.6f %zu %zu\n", wall, cpu, r.work.steps, sys->grainCount());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr,
                 "usage: %s prepare|check|run A|B paper|wide DIR|STEPS [DUMP]\n", argv[0]);
    return 2;
  }
  const std::string what = argv[1];
  const ModelType type = std::strcmp(argv[2], "A") == 0 ? ModelType::A : ModelType::B;
  const bench::PileSize size = std::strcmp(argv[3], "wide") == 0 ? bench::PileSize::Wide
                                                                 : bench::PileSize::Paper;
  try {
    if (what == "prepare") return prepare(type, size, argv[4]);
    if (what == "check" && argc > 5) return check(type, size, argv[5]);
    if (what == "run") return run(type, size, std::atol(argv[4]));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "unknown command %s\n", what.c_str());
  return 2;
}
