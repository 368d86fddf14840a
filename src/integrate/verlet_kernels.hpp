#pragma once
/// The per-grain loops of the velocity Verlet step (internal to the library), compiled for
/// several instruction sets with the same bits (GRAINPILE_CLONES).
#include <cstddef>

namespace grainpile::integrate::verlet_kernels {

/// Keeps the step start (x0, v0), then x += h v + h^2/2 a, vHalf = v + h/2 a, v = vHalf + h/2 a.
void drift(double* x, double* v, const double* acc, double* x0, double* v0, double* vHalf,
           double h, std::size_t n);

/// v = vHalf + h/2 a.
void kick(double* v, const double* vHalf, const double* acc, double h, std::size_t n);

}  // namespace grainpile::integrate::verlet_kernels
