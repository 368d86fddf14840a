// Model C (tangential friction and rotation) against analytic answers, for both integrators.
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <iomanip>
#include <memory>
#include <vector>

#include "grainpile/core/error.hpp"
#include "grainpile/engine/force_engine.hpp"
#include "grainpile/integrate/arkode_integrator.hpp"
#include "grainpile/integrate/system_dynamics.hpp"
#include "grainpile/integrate/verlet_integrator.hpp"
#include "model_fixtures.hpp"

using namespace grainpile;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

constexpr double kR = 1e-3, kM = 4.4e-4, kK = 1e6, kG = 9.81;
constexpr double kDeg = M_PI / 180.0;

ModelParams modelC(double mu, double restitution, double zeta) {
  ModelParams p = test::modelParams(ModelType::C, 0.0, restitution);
  p.friction.friction = mu;
  p.friction.tangentialDamping = zeta;
  return p;
}

/// The integrators the analytic tests run with: Verlet at a tenth of a percent of the
/// contact's period, ARKODE's Dormand-Prince at a tight tolerance.
std::vector<std::unique_ptr<integrate::Integrator>> integrators() {
  std::vector<std::unique_ptr<integrate::Integrator>> all;
  all.push_back(std::make_unique<integrate::VerletIntegrator>(integrate::VerletParams{1e-6}));
  integrate::ArkodeParams ap;
  ap.relativeTolerance = 1e-8;
  ap.absoluteTolerancePosition = 1e-13;
  ap.absoluteToleranceVelocity = 1e-10;
  all.push_back(std::make_unique<integrate::ArkodeIntegrator>(ap));
  return all;
}

/// A state of the model C layout (angles, spins, empty slots).
State withModel(const model::System& sys, const State& mech) { return sys.withModelComponents(mech); }

/// One disk resting on the flat floor of a cosine base of zero amplitude (a flat incline once
/// tilted), at the static overlap of the floor's Hertz law under m g cos(theta).
struct DiskOnFloor {
  DiskOnFloor(ModelParams p, double theta) {
    p.base.type = BaseType::Cosine;
    p.base.cosineAmplitude = 0.0;
    State s(1);
    const double floorY = 0.5 * std::sqrt(3.0) * 2 * kR - kR;
    // Floor force k (2 delta)^{3/2} = m g cos(theta).
    delta = 0.5 * std::pow(kM * kG * std::cos(theta) / kK, 2.0 / 3.0);
    s.posX() << 0.05 + kR;  // between two of the (unused) base row's disks, which makePile checks
    s.posY() << floorY + kR - delta;
    pile = model::makePile(0.1, GrainParams{}, {kR}, {kM}, s, 0.01);
    system = std::make_unique<model::System>(p, pile);
    system->setTilt(theta);
    state = withModel(*system, pile.initial);
  }
  double& vx() { return state.values[2]; }
  double& omega() { return state.values[system->spinOffset()]; }
  model::Pile pile;
  std::unique_ptr<model::System> system;
  State state;
  double delta = 0;
};

/// Advances s to t through every sample time of the callback (every dt).
void run(integrate::Integrator& integrator, const integrate::Dynamics& dyn, State& s, double tEnd, double dt,
         const std::function<void(const State&)>& sample = {}) {
  for (long k = 1; double(k) * dt <= tEnd * (1 + 1e-12); ++k) {
    integrator.advance(dyn, s, double(k) * dt, nullptr, nullptr);
    if (sample) sample(s);
  }
}

/// The disk's acceleration and angular acceleration between 0.02 s (the contact's transient
/// gone) and 0.05 s; and vx, omega at 0.02 s.
struct Rates {
  double a, alpha, vxStart, omegaStart;
};
Rates ratesBetween(integrate::Integrator& integrator, DiskOnFloor& d) {
  integrate::SystemDynamics dyn(*d.system);
  run(integrator, dyn, d.state, 0.02, 0.02);
  const double v1 = d.vx(), w1 = d.omega();
  run(integrator, dyn, d.state, 0.05, 0.05);
  return {(d.vx() - v1) / 0.03, (d.omega() - w1) / 0.03, v1, w1};
}

}  // namespace

TEST_CASE("Model C: a disk on an incline rolls at (2/3) g sin(theta) while tan(theta) <= 3 mu", "[model][friction]") {
  const double theta = 20 * kDeg, mu = 0.5;  // tan = 0.36 < 1.5
  for (auto& integrator : integrators()) {
    DiskOnFloor d(modelC(mu, 0.75, 0.5), theta);
    const Rates r = ratesBetween(*integrator, d);
    const double a = r.a, w1 = r.omegaStart;
    // The lever arm is r - delta (the contact at the floor): a = g sin / (1 + r^2 / (2 arm^2)).
    const double arm = kR - d.delta;
    const double expected = kG * std::sin(theta) / (1 + kR * kR / (2 * arm * arm));
    INFO(integrator->describe() << ": a = " << a << ", (2/3) g sin = " << 2.0 / 3.0 * kG * std::sin(theta));
    CHECK_THAT(a, WithinRel(expected, 2e-3));
    CHECK_THAT(a, WithinRel(2.0 / 3.0 * kG * std::sin(theta), 4e-3));
    // Rolling: the contact point is at rest, v = -arm omega.
    CHECK_THAT(d.vx(), WithinRel(-arm * d.omega(), 1e-3));
    CHECK(w1 < 0);
  }
}

TEST_CASE("Model C: beyond tan(theta) = 3 mu the disk slips at g (sin - mu cos)", "[model][friction]") {
  const double theta = 30 * kDeg, mu = 0.1;  // tan = 0.58 > 0.3
  for (auto& integrator : integrators()) {
    DiskOnFloor d(modelC(mu, 0.75, 0.5), theta);
    const Rates r = ratesBetween(*integrator, d);
    const double a = r.a, alpha = r.alpha;
    const double arm = kR - d.delta;
    INFO(integrator->describe() << ": a = " << a);
    CHECK_THAT(a, WithinRel(kG * (std::sin(theta) - mu * std::cos(theta)), 2e-3));
    // The torque of mu m g cos(theta) at the lever arm spins the disk up: I alpha = -arm mu m g cos.
    CHECK_THAT(alpha, WithinRel(-arm * mu * kM * kG * std::cos(theta) / (0.5 * kM * kR * kR), 2e-3));
    CHECK(d.vx() + arm * d.omega() > 0.01);  // still slipping
  }
}

TEST_CASE("Model C: a disk spun on a flat base reaches pure rolling at omega_0 r / 3", "[model][friction]") {
  const double omega0 = 50.0;
  for (auto& integrator : integrators()) {
    DiskOnFloor d(modelC(0.3, 0.75, 0.5), 0.0);
    d.omega() = omega0;  // counter-clockwise: the contact point moves +x, friction pushes -x
    integrate::SystemDynamics dyn(*d.system);
    run(*integrator, dyn, d.state, 0.04, 0.04);
    const double arm = kR - d.delta;
    // Angular momentum about the contact point is conserved: I omega_0 = I omega + m arm (-v),
    // rolling v = -arm omega: v = -omega_0 I arm / (I + m arm^2) (= -omega_0 r / 3 at arm = r).
    const double inertia = 0.5 * kM * kR * kR;
    INFO(integrator->describe() << ": v = " << d.vx() << ", omega_0 r / 3 = " << omega0 * kR / 3);
    CHECK_THAT(d.vx(), WithinRel(-omega0 * inertia * arm / (inertia + kM * arm * arm), 1e-3));
    CHECK_THAT(d.vx(), WithinRel(-omega0 * kR / 3, 3e-3));
    CHECK_THAT(d.vx(), WithinRel(-arm * d.omega(), 1e-3));  // rolling
  }
}

TEST_CASE("Model C: a sticking contact oscillates at the frequency of k_t on the tangential mass", "[model][friction]") {
  // A disk at rest on the floor, kicked sideways: mu so large that it never slides, no
  // tangential damping. The contact's relative coordinate u = x + arm phi obeys
  // u'' = -k_t (1/m + arm^2 / I) u, k_t = kappa dF_n/d(delta) at the static overlap.
  for (auto& integrator : integrators()) {
    DiskOnFloor d(modelC(100.0, 0.75, 0.0), 0.0);
    d.vx() = 1e-4;
    integrate::SystemDynamics dyn(*d.system);
    const double arm = kR - d.delta;
    const double kt = (2.0 / 7.0) * 1.5 * kK * std::sqrt(2 * d.delta) * 2;  // the mirror pair's overlap 2 delta
    const double omegaT = std::sqrt(kt * (1 / kM + arm * arm / (0.5 * kM * kR * kR)));
    const double period = 2 * M_PI / omegaT;
    // Zero crossings of the contact-point velocity v_x + arm omega (sampled at period / 400).
    std::vector<double> crossings;
    double previous = d.vx() + arm * d.omega(), tPrev = 0;
    run(*integrator, dyn, d.state, 10 * period, period / 400, [&](const State& s) {
      const double u = s.values[2] + arm * s.values[d.system->spinOffset()];
      if ((previous > 0) != (u > 0)) crossings.push_back(tPrev + (s.time - tPrev) * previous / (previous - u));
      previous = u;
      tPrev = s.time;
    });
    REQUIRE(crossings.size() >= 18);
    const double measured = 2 * (crossings.back() - crossings.front()) / double(crossings.size() - 1);
    INFO(integrator->describe() << ": period " << measured << " s, expected " << period << " s");
    CHECK_THAT(measured, WithinRel(period, 2e-3));
  }
}

namespace {

/// Two disks in free space (no gravity), about to collide obliquely.
struct TwoDisks {
  TwoDisks(ModelParams p, double vn, double vt) {
    p.gravity = 0.0;
    p.hertz.referenceSpeed = vn;
    State s(2);
    s.posX() << 0.05 - 1.0005 * kR, 0.05 + 1.0005 * kR;
    s.posY() << 0.05, 0.05;
    s.velX() << 0.5 * vn, -0.5 * vn;
    s.velY() << 0.5 * vt, -0.5 * vt;
    pile = model::makePile(0.1, GrainParams{}, {kR, kR}, {kM, kM}, s, 0.0);
    system = std::make_unique<model::System>(p, pile);
    state = withModel(*system, pile.initial);
  }
  /// Total angular momentum about the origin, spins included [kg m^2 / s].
  double angularMomentum(const State& s) const {
    double l = 0;
    for (std::size_t i = 0; i < 2; ++i)
      l += kM * (s.values[i] * s.values[6 + i] - s.values[2 + i] * s.values[4 + i]) +
           system->inertia()[i] * s.values[system->spinOffset() + i];
    return l;
  }
  model::Pile pile;
  std::unique_ptr<model::System> system;
  State state;
};

}  // namespace

TEST_CASE("Model C: a collision that slides throughout transfers mu times the normal impulse", "[model][friction]") {
  // Sliding throughout needs v_t > (1 + e) 3 mu v_n (the impulse that would stop the slip).
  const double mu = 0.1, vn = 0.1, vt = 0.3;
  for (auto& integrator : integrators()) {
    TwoDisks d(modelC(mu, 1.0, 0.0), vn, vt);
    integrate::SystemDynamics dyn(*d.system);
    const double l0 = d.angularMomentum(d.state);
    // Impulses on disk 0 along the instantaneous normal and tangent.
    double pn = 0, pt = 0;
    State previous = d.state;
    const double tc = model::hertzContactTime(kK, 0.5 * kM, vn);
    run(*integrator, dyn, d.state, 2 * tc, tc / 2000, [&](const State& s) {
      const double dx = 0.5 * (s.values[0] - s.values[1] + previous.values[0] - previous.values[1]);
      const double dy = 0.5 * (s.values[2] - s.values[3] + previous.values[2] - previous.values[3]);
      const double dist = std::hypot(dx, dy), nx = dx / dist, ny = dy / dist;
      const double dvx = s.values[4] - previous.values[4], dvy = s.values[6] - previous.values[6];
      pn += kM * (dvx * nx + dvy * ny);
      pt += kM * (-dvx * ny + dvy * nx);
      previous = s;
    });
    REQUIRE(d.state.values[1] - d.state.values[0] > 2 * kR);  // apart again
    INFO(integrator->describe() << ": P_n = " << pn << ", P_t = " << pt);
    CHECK_THAT(std::fabs(pt), WithinRel(mu * std::fabs(pn), 5e-3));
    CHECK(d.state.values[6] < 0.5 * vt);  // against disk 0's tangential motion (+y relative to disk 1)
    CHECK_THAT(d.angularMomentum(d.state), WithinAbs(l0, 1e-9 * std::fabs(l0) + 1e-15));
  }
}

TEST_CASE("Model C: angular momentum is conserved in sticking and sliding collisions", "[model][friction]") {
  for (double mu : {0.05, 0.5, 100.0}) {
    for (auto& integrator : integrators()) {
      TwoDisks d(modelC(mu, 0.75, 0.5), 0.2, 0.1);
      integrate::SystemDynamics dyn(*d.system);
      const double l0 = d.angularMomentum(d.state);
      const double tc = model::hertzContactTime(kK, 0.5 * kM, 0.2);
      run(*integrator, dyn, d.state, 3 * tc, 3 * tc);
      const double spin = d.state.values[d.system->spinOffset()];
      INFO(integrator->describe() << ", mu " << mu << ": L0 " << l0 << ", spin " << spin);
      CHECK(std::fabs(spin) > 1.0);  // the collision did spin the disks
      CHECK_THAT(d.angularMomentum(d.state), WithinAbs(l0, 1e-9 * std::fabs(l0)));
    }
  }
}

TEST_CASE("Model C at mu = 0 moves the grains bitwise as model B does, and never spins them", "[model][friction]") {
  // A jostled 3 x 12 pile under tilted gravity: contacts open and close with the base, the
  // walls and each other. Without friction the tangential force is exactly 0.
  const model::Pile pile = test::smallPile({12, 11, 12}, 1e-5, 5, 0.02, 1.0);
  ModelParams b = test::modelParams(ModelType::B, 0.0, 0.75);
  ModelParams c = b;
  c.type = ModelType::C;
  c.friction.friction = 0.0;
  model::System sb(b, pile), sc(c, pile);
  sb.setTilt(0.3);
  sc.setTilt(0.3);
  integrate::SystemDynamics db(sb), dc(sc);
  State yb = pile.initial, yc = withModel(sc, pile.initial);
  integrate::VerletIntegrator vb({2e-6}), vc({2e-6});
  vb.advance(db, yb, 0.05, nullptr, nullptr);
  vc.advance(dc, yc, 0.05, nullptr, nullptr);
  const std::size_t n = pile.grainCount();
  CHECK(std::equal(yb.values.begin(), yb.values.end(), yc.values.begin()));
  for (std::size_t i = 0; i < n; ++i) CHECK(yc.values[sc.spinOffset() + i] == 0.0);
  // ... and contacts were recorded on the way.
  std::size_t slots = 0;
  for (std::size_t k = 0; k < n * model::System::kSlots; ++k) slots += yc.values[sc.codeOffset() + k] >= 0 ? 1 : 0;
  CHECK(slots > n);
}

TEST_CASE("Model C: with every dissipation off the energy is conserved at a steady overlap, and never grows", "[model][friction]") {
  // e = 1, no tangential dashpot, mu so large that nothing slides, elastic walls.
  // (1) The sticking disk on the floor (overlap constant): k_t is constant and the energy,
  // springs included, is conserved to the integrator's accuracy.
  for (auto& integrator : integrators()) {
    DiskOnFloor d(modelC(1e6, 1.0, 0.0), 0.0);
    d.vx() = 1e-3;
    engine::ForceEngine engine(*d.system);
    integrate::SystemDynamics dyn(engine);
    const double e0 = engine.totalEnergy(d.state.data()), k0 = d.system->kineticEnergy(d.state.data());
    double worst = 0;
    run(*integrator, dyn, d.state, 0.02, 1e-4, [&](const State& y) {
      worst = std::max(worst, std::fabs(engine.totalEnergy(y.data()) - e0));
    });
    INFO(integrator->describe() << ": largest |E - E0| = " << worst / k0 << " of K0");
    CHECK(worst < 1e-5 * k0);
  }
  // (2) A pile of 3 x 12 grains thrown at 0.05 m/s, 0.2 s of collisions: k_t follows the
  // overlap (kappa dF_n/d delta ~ delta^{1/2}), so a stretched spring that unloads gives up
  // its energy without work (dE/dt = (1/2) dk_t/dt xi^2): the energy falls, it never rises.
  const model::Pile pile = test::smallPile({12, 11, 12}, 1e-5, 9, 0.05, 1.0);
  model::System sys(modelC(1e6, 1.0, 0.0), pile);
  sys.setTilt(0.2);
  for (auto& integrator : integrators()) {
    engine::ForceEngine engine(sys);
    integrate::SystemDynamics dyn(engine);
    State s = withModel(sys, pile.initial);
    engine.updateContacts(0.0, s.data());  // the contacts of the start, before counting late ones
    const std::size_t lateAtStart = engine.lateContacts();
    const double e0 = engine.totalEnergy(s.data()), k0 = sys.kineticEnergy(s.data());
    double highest = -1e300;
    run(*integrator, dyn, s, 0.2, 0.002, [&](const State& y) {
      highest = std::max(highest, engine.totalEnergy(y.data()) - e0);
    });
    INFO(integrator->describe() << ": largest E - E0 = " << highest / k0 << " of K0");
    CHECK(highest < 1e-3 * k0);
    CHECK(engine.lateContacts() == lateAtStart);
  }
}

TEST_CASE("Model C: a full contact table stops the run with the grain and the time", "[model][friction]") {
  const model::Pile pile = test::smallPile({12, 11, 12}, 0.0, 5);
  model::System sys(modelC(0.3, 0.75, 0.5), pile);
  engine::ForceEngine engine(sys);
  State s = withModel(sys, pile.initial);
  engine.updateContacts(0.0, s.data());  // the lattice: at most 3 pairs, 2 base disks, 1 wall a grain
  // Grains 0-15 crowded within 1e-5 m sideways of grain 0: grain 0 has 15 partners in the margin.
  const std::size_t n = pile.grainCount();
  for (std::size_t i = 1; i < 16; ++i) {
    s.values[i] = s.values[0] + 1e-6 * double(i);
    s.values[n + i] = s.values[n] + 1e-6 * double(i);
  }
  try {
    engine.updateContacts(0.5, s.data());
    FAIL("no error");
  } catch (const NumericalError& e) {
    CHECK(std::string(e.what()).find("contact table is full") != std::string::npos);
    CHECK(e.time() == 0.5);
    CHECK(e.grain() == 0);
  }
}

TEST_CASE("Model C reads a slot code between two step ends' values as the nearest valid partner or none", "[model][friction]") {
  // ARKODE's dense output evaluates the forces at interpolated states, whose codes may lie
  // between two step ends' (a run once met 823.444 in grain 823's table: itself).
  const model::Pile pile = test::smallPile({12, 11, 12}, 1e-5, 5, 0.02, 1.0);
  model::System sys(modelC(0.3, 0.75, 0.5), pile);
  sys.setTilt(0.3);
  engine::ForceEngine engine(sys);
  integrate::SystemDynamics dyn(engine);
  State clean = withModel(sys, pile.initial);
  engine.updateContacts(0.0, clean.data());
  const std::size_t n = pile.grainCount(), slots = model::System::kSlots;
  for (std::size_t k = 0; k < n * slots; ++k) clean.values[sys.elongationOffset() + k] = clean.values[sys.codeOffset() + k] >= 0 ? 1e-7 : 0.0;
  State noisy = clean;
  std::size_t free = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < slots; ++k) {
      double& c = noisy.values[sys.codeOffset() + i * slots + k];
      if (c != model::ContactCode::kEmpty) c += 1e-13;  // a valid partner, off by rounding
      else if (free++ % 2 == 0) c = double(i) + 0.444;    // an empty slot reading as itself
      else c = -0.6;                                      // or as a code that names nothing
    }
  }
  std::vector<double> a(noisy.size()), b(noisy.size());
  dyn.rhs(0.0, clean.data(), a.data());
  dyn.rhs(0.0, noisy.data(), b.data());
  for (std::size_t k = 0; k < a.size(); ++k) {
    INFO("component " << k);
    REQUIRE(std::isfinite(b[k]));
  }
  std::size_t differing = 0, first = 0;
  for (std::size_t k = 0; k < a.size(); ++k)
    if (a[k] != b[k] && differing++ == 0) first = k;
  INFO("first differing component " << first << " of " << a.size() << " (" << a[first] << " vs " << b[first] << ")");
  CHECK(differing == 0);
}

TEST_CASE("Model C: an oblique two-disk collision that sticks oscillates on the two disks' tangential mass", "[model][friction]") {
  // Two disks, no gravity, e = 1, no tangential dashpot, mu so large that the contact never
  // slides. The slip velocity v_t of the contact points obeys, with the spring's elongation
  // u (u' = v_t), the spin omega of each disk and the overlap delta (d = 2r - delta):
  //   v_t' = -k_t u / m_t + (w / d) delta' + delta' omega,  1/m_t = 2/m + 2 a^2 / I,
  //   omega' = a k_t u / I,   m_eff delta'' = -k_n delta^{3/2} - m_eff w^2 / d,
  // k_t = kappa (3/2) k_n delta^{1/2}, a = r - delta/2, w = v_t + 2 a omega the centres'
  // relative tangential velocity (the terms in w and omega: the contact normal turns and
  // the lever arm shortens during the contact). Integrated by RK4 in the test, these give
  // the slip velocity at separation; kappa = 5 makes it several half-periods of k_t on m_t.
  const double vn = 0.1, vt = 0.01, kappa = 5.0;
  ModelParams p = modelC(1e6, 1.0, 0.0);
  p.friction.tangentialStiffness = kappa;
  const double meff = 0.5 * kM, inertia = 0.5 * kM * kR * kR;
  auto rates = [&](const double* s, double* d) {
    // s: delta, delta', u, v_t, omega
    const double delta = std::max(s[0], 0.0), arm = kR - 0.5 * delta, dist = 2 * kR - s[0];
    const double kt = kappa * 1.5 * kK * std::sqrt(delta);
    const double w = s[3] + 2 * arm * s[4];
    d[0] = s[1];
    d[1] = -kK * delta * std::sqrt(delta) / meff - w * w / dist;
    d[2] = s[3];
    d[3] = -kt * s[2] * (2.0 / kM + 2.0 * arm * arm / inertia) + (w / dist) * s[1] + s[1] * s[4];
    d[4] = arm * kt * s[2] / inertia;
  };
  // The engine's t for disk 0 (left of disk 1) points along -y: the initial slip is -vt.
  double s[5] = {0.0, vn, 0.0, -vt, 0.0};
  const double tc = model::hertzContactTime(kK, meff, vn);
  const double h = tc / 200000;
  for (int step = 0; step < 400000; ++step) {
    double k1[5], k2[5], k3[5], k4[5], tmp[5];
    rates(s, k1);
    for (int q = 0; q < 5; ++q) tmp[q] = s[q] + 0.5 * h * k1[q];
    rates(tmp, k2);
    for (int q = 0; q < 5; ++q) tmp[q] = s[q] + 0.5 * h * k2[q];
    rates(tmp, k3);
    for (int q = 0; q < 5; ++q) tmp[q] = s[q] + h * k3[q];
    rates(tmp, k4);
    for (int q = 0; q < 5; ++q) s[q] += h / 6 * (k1[q] + 2 * k2[q] + 2 * k3[q] + k4[q]);
    if (s[0] < 0) break;
  }
  const double slipEnd = s[3];
  REQUIRE(std::fabs(slipEnd) > 0.2 * vt);  // not a trivial end point
  for (auto& integrator : integrators()) {
    TwoDisks d(p, vn, vt);
    integrate::SystemDynamics dyn(*d.system);
    // To the separation (the first sample, every tc / 4000, with the centres 2 r apart after
    // contact), where the slip is measured along the contact's tangent of that moment.
    bool touched = false, apart = false;
    State atSeparation = d.state;
    run(*integrator, dyn, d.state, 2 * tc, tc / 4000, [&](const State& y) {
      const double gap = std::hypot(y.values[0] - y.values[1], y.values[2] - y.values[3]) - 2 * kR;
      if (gap < 0) touched = true;
      if (touched && !apart && gap >= 0) {
        apart = true;
        atSeparation = y;
      }
    });
    REQUIRE(apart);
    const double* y = atSeparation.values.data();
    const double dx = y[0] - y[1], dy = y[2] - y[3], dist = std::hypot(dx, dy);
    const double tx = -dy / dist, ty = dx / dist;
    const double* w = y + d.system->spinOffset();
    const double slip = (y[4] - y[5]) * tx + (y[6] - y[7]) * ty - kR * w[0] - kR * w[1];
    INFO(integrator->describe() << ": slip velocity at separation " << slip << " m/s, reduced equations " << slipEnd);
    // Measured: 1.7e-3 vt (Verlet at dt = 1e-6 s, first order here: the elongation's rate
    // jumps at first contact) and 4e-4 vt (ARKODE). Without the disks' rotational inertia in
    // m_t the slip would end at a quite different phase.
    CHECK_THAT(slip, WithinAbs(slipEnd, 3e-3 * vt));
  }
}
