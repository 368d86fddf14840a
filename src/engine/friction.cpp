#include "friction.hpp"

#include <cmath>
#include <string>

#include "grainpile/core/error.hpp"
#include "contact_lists.hpp"

namespace grainpile::engine::detail {

namespace {
using model::ContactCode;
using model::System;
constexpr std::size_t kSlots = System::kSlots;
}  // namespace

Friction::Friction(const System& system)
    : system_(system),
      mu_(system.params().friction.friction),
      kappa_(system.params().friction.tangentialStiffness),
      zeta_(system.params().friction.tangentialDamping) {}

double Friction::decode(double c, std::size_t i) const {
  if (c == ContactCode::kEmpty) return c;  // most slots
  const double r = std::nearbyint(c);
  const std::size_t n = system_.grainCount();
  const bool row = system_.baseType() == BaseType::ImmobileRow;
  if (r >= 0.0) {
    if (!(r < double(n + system_.baseRow().x().size()))) return ContactCode::kEmpty;
    const auto k = static_cast<std::size_t>(r);
    if (k < n) return k > i ? r : ContactCode::kEmpty;
    return row ? r : ContactCode::kEmpty;
  }
  if (r == ContactCode::kLeftWall || r == ContactCode::kRightWall) return r;
  if (r == ContactCode::kFloor && !row) return r;
  return ContactCode::kEmpty;
}

Friction::Contact Friction::contact(const double* y, std::size_t i, double code, double& gap) const {
  const std::size_t n = system_.grainCount();
  const double* x = y;
  const double* h = y + n;
  const double* vx = y + 2 * n;
  const double* vy = y + 3 * n;
  const double* omega = y + system_.spinOffset();
  const double ri = system_.radius()[i], mi = system_.mass()[i];
  const model::HertzLaw& law = *system_.hertzLaw();
  Contact c;
  double overlap = 0.0;     // the law's overlap (the mirror pair's for a wall or the floor)
  double jacobian = 1.0;    // d(law overlap) / d(geometric overlap)
  double massC = mi;        // the contact's reduced mass m_c
  double vtPartner = 0.0;   // the partner's contact-point velocity along t
  if (code >= 0.0) {
    const auto k = static_cast<std::size_t>(code);
    double dx, dy, contactDist, vrx = vx[i], vry = vy[i], partnerRadius;
    if (k < n) {
      dx = x[i] - x[k];
      dy = h[i] - h[k];
      partnerRadius = system_.radius()[k];
      vrx -= vx[k];
      vry -= vy[k];
      massC = mi * system_.mass()[k] / (mi + system_.mass()[k]);
      c.partner = long(k);
    } else {
      const model::BaseRow& row = system_.baseRow();
      dx = x[i] - row.x()[k - n];
      dy = h[i];
      partnerRadius = row.radius();
    }
    contactDist = ri + partnerRadius;
    const double d = std::sqrt(dx * dx + dy * dy);
    gap = d - contactDist;
    if (!(gap < 0.0)) return c;
    c.touching = true;
    c.nx = dx / d;
    c.ny = dy / d;
    c.tx = -c.ny;
    c.ty = c.nx;
    overlap = -gap;
    const double vn = vrx * c.nx + vry * c.ny;
    c.fn = law.force(d, contactDist, vn, massC);
    c.armI = ri - 0.5 * overlap;
    c.armJ = partnerRadius - 0.5 * overlap;
    if (c.partner >= 0) vtPartner = c.armJ * omega[k];
    c.vt = vrx * c.tx + vry * c.ty - c.armI * omega[i] - vtPartner;
  } else {
    double dist, fn = 0.0;
    if (code == ContactCode::kLeftWall) {
      dist = x[i];
      c.nx = 1.0, c.ny = 0.0;
    } else if (code == ContactCode::kRightWall) {
      dist = system_.boxWidth() - x[i];
      c.nx = -1.0, c.ny = 0.0;
    } else {
      dist = h[i] - system_.cosineBase().floorHeight();
      c.nx = 0.0, c.ny = 1.0;
    }
    gap = dist - ri;
    if (!(gap < 0.0)) return c;
    c.touching = true;
    c.tx = -c.ny;
    c.ty = c.nx;
    if (code == ContactCode::kFloor) {
      system_.cosineBase().floorForce(law, h[i], vy[i], ri, mi, fn);
    } else {
      system_.walls().force(law, x[i], vx[i], ri, mi, fn);
    }
    c.fn = std::fabs(fn);
    overlap = -2.0 * gap;
    jacobian = 2.0;
    c.armI = dist;
    c.vt = vx[i] * c.tx + vy[i] * c.ty - c.armI * omega[i];
  }
  c.kt = kappa_ * 1.5 * law.stiffness() * std::sqrt(overlap) * jacobian;
  c.ct = 2.0 * zeta_ * std::sqrt(c.kt * massC / 3.0);
  return c;
}

double Friction::gap(const double* y, std::size_t i, double c) const {
  const std::size_t n = system_.grainCount();
  const double x = y[i], h = y[n + i], r = system_.radius()[i];
  if (c >= 0.0) {
    const auto k = static_cast<std::size_t>(c);
    // The expressions of contact(), so that both give the same bits.
    double dx, dy, partnerRadius;
    if (k < n) {
      dx = x - y[k];
      dy = h - y[n + k];
      partnerRadius = system_.radius()[k];
    } else {
      dx = x - system_.baseRow().x()[k - n];
      dy = h;
      partnerRadius = system_.baseRow().radius();
    }
    const double contactDist = r + partnerRadius;
    return std::sqrt(dx * dx + dy * dy) - contactDist;
  }
  if (c == ContactCode::kLeftWall) return x - r;
  if (c == ContactCode::kRightWall) return system_.boxWidth() - x - r;
  return h - system_.cosineBase().floorHeight() - r;
}

void Friction::law(const Contact& c, double xi, double& ft, double& rate) const {
  const double limit = mu_ * c.fn;
  const double spring = c.kt * xi;
  if (std::fabs(spring) >= limit) {
    // Sliding: the force at the Coulomb limit; the spring grows no further.
    ft = xi > 0.0 ? -limit : (xi < 0.0 ? limit : 0.0);
    rate = xi * c.vt > 0.0 ? 0.0 : c.vt;
    return;
  }
  const double trial = -(spring + c.ct * c.vt);
  ft = trial > limit ? limit : (trial < -limit ? -limit : trial);
  rate = c.vt;
}

void Friction::forces(const double* y, const NeighbourList& list, const ContactLists& lists,
                      double* force, double* torque, double* rate) const {
  const std::size_t n = system_.grainCount();
  const double* xi = y + system_.elongationOffset();
  const double* code = y + system_.codeOffset();
  for (std::size_t i = 0; i < n; ++i) torque[i] = 0.0;
  const auto apply = [&](std::size_t i, const Contact& c, double ft) {
    force[2 * i] += ft * c.tx;
    force[2 * i + 1] += ft * c.ty;
    torque[i] -= c.armI * ft;
    if (c.partner >= 0) {
      const auto j = std::size_t(c.partner);
      force[2 * j] -= ft * c.tx;
      force[2 * j + 1] -= ft * c.ty;
      torque[j] -= c.armJ * ft;
    }
  };
  decoded_.resize(n * kSlots);
  for (std::size_t s = 0; s < n * kSlots; ++s) decoded_[s] = decode(code[s], s / kSlots);
  const auto hasSlot = [&](std::size_t i, double partner) {
    for (std::size_t k = 0; k < kSlots; ++k)
      if (decoded_[i * kSlots + k] == partner) return true;
    return false;
  };
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < kSlots; ++k) {
      const std::size_t s = i * kSlots + k;
      rate[s] = 0.0;
      const double partner = decoded_[s];
      if (partner == ContactCode::kEmpty) continue;
      double gap;
      const Contact c = contact(y, i, partner, gap);
      if (!c.touching) continue;
      double ft;
      law(c, xi[s], ft, rate[s]);
      apply(i, c, ft);
    }
  }
  // Touching contacts without a slot: the dashpot alone (xi = 0), no rate.
  const auto unslotted = [&](std::size_t i, double partner) {
    if (hasSlot(i, partner)) return;
    double gap;
    const Contact c = contact(y, i, partner, gap);
    if (!c.touching) return;
    double ft, unused;
    law(c, 0.0, ft, unused);
    apply(i, c, ft);
  };
  const std::uint32_t* first = list.first();
  const std::uint32_t* second = list.second();
  const double* x = y;
  const double* h = y + n;
  const std::vector<double>& radius = system_.radius();
  for (std::size_t p = 0; p < list.pairCount(); ++p) {
    const std::uint32_t i = first[p], j = second[p];
    const double dx = x[i] - x[j], dy = h[i] - h[j], contactDist = radius[i] + radius[j];
    if (dx * dx + dy * dy < contactDist * contactDist) unslotted(i, double(j));
  }
  if (system_.baseType() == BaseType::ImmobileRow) {
    for (std::size_t e = 0; e < lists.baseGrain.grain.size(); ++e)
      unslotted(lists.baseGrain.grain[e], double(n + lists.baseIndex[e]));
  } else {
    for (std::uint32_t i : lists.floorGrains.grain) unslotted(i, ContactCode::kFloor);
  }
  for (std::uint32_t i : lists.wallGrains.grain) {
    unslotted(i, ContactCode::kLeftWall);
    unslotted(i, ContactCode::kRightWall);
  }
}

double Friction::springEnergy(const double* y) const {
  const std::size_t n = system_.grainCount();
  const double* xi = y + system_.elongationOffset();
  const double* code = y + system_.codeOffset();
  double e = 0.0;
  for (std::size_t s = 0; s < n * kSlots; ++s) {
    const double partner = decode(code[s], s / kSlots);
    if (partner == ContactCode::kEmpty) continue;
    double gap;
    const Contact c = contact(y, s / kSlots, partner, gap);
    if (c.touching) e += 0.5 * c.kt * xi[s] * xi[s];
  }
  return e;
}

std::size_t Friction::updateSlots(double t, double* y, const NeighbourList& list, const ContactLists& lists) const {
  const std::size_t n = system_.grainCount();
  double* xi = y + system_.elongationOffset();
  double* code = y + system_.codeOffset();
  const double margin = system_.slotMargin();
  // Release: not touching, xi = 0; beyond the margin, the slot is free. (Codes are written
  // back as exact integers.)
  for (std::size_t s = 0; s < n * kSlots; ++s) {
    code[s] = decode(code[s], s / kSlots);
    if (code[s] == ContactCode::kEmpty) {
      xi[s] = 0.0;
      continue;
    }
    const double g = gap(y, s / kSlots, code[s]);
    if (g >= 0.0) xi[s] = 0.0;
    if (g > margin) code[s] = ContactCode::kEmpty;
  }
  std::size_t late = 0;
  const auto ensure = [&](std::size_t i, double partner, double gap) {
    if (!(gap < margin)) return;
    std::size_t freeSlot = kSlots;
    for (std::size_t k = 0; k < kSlots; ++k) {
      const double c = code[i * kSlots + k];
      if (c == partner) return;
      if (c == ContactCode::kEmpty && freeSlot == kSlots) freeSlot = k;
    }
    if (freeSlot == kSlots)
      throw NumericalError("model C: more than " + std::to_string(kSlots) +
                               " contacts within the slot margin (the contact table is full)",
                           t, i);
    code[i * kSlots + freeSlot] = partner;
    xi[i * kSlots + freeSlot] = 0.0;
    if (gap < 0.0) ++late;
  };
  const double* x = y;
  const double* h = y + n;
  const std::vector<double>& radius = system_.radius();
  const std::uint32_t* first = list.first();
  const std::uint32_t* second = list.second();
  for (std::size_t p = 0; p < list.pairCount(); ++p) {
    const std::uint32_t i = first[p], j = second[p];
    const double gap = std::hypot(x[i] - x[j], h[i] - h[j]) - (radius[i] + radius[j]);
    ensure(i, double(j), gap);
  }
  if (system_.baseType() == BaseType::ImmobileRow) {
    const model::BaseRow& row = system_.baseRow();
    for (std::size_t e = 0; e < lists.baseGrain.grain.size(); ++e) {
      const std::uint32_t i = lists.baseGrain.grain[e], b = lists.baseIndex[e];
      const double gap = std::hypot(x[i] - row.x()[b], h[i]) - (radius[i] + row.radius());
      ensure(i, double(n + b), gap);
    }
  } else {
    const double floor = system_.cosineBase().floorHeight();
    for (std::size_t i = 0; i < n; ++i) ensure(i, ContactCode::kFloor, h[i] - floor - radius[i]);
  }
  const double width = system_.boxWidth();
  for (std::size_t i = 0; i < n; ++i) {
    ensure(i, ContactCode::kLeftWall, x[i] - radius[i]);
    ensure(i, ContactCode::kRightWall, width - x[i] - radius[i]);
  }
  return late;
}

}  // namespace grainpile::engine::detail
