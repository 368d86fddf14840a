#include "vector_ops.hpp"

#include <nvector/nvector_serial.h>

#include <cmath>
#include <cstddef>
#include <cstring>

#include "../core/simd_clones.hpp"

// External linkage on purpose (simd_clones.hpp).
namespace grainpile::integrate::vector_kernels {

using Index = std::size_t;

// ---- element-wise kernels; the argument order follows the operation -------------------

GRAINPILE_CLONES void axpy(double a, const double* x, double* y, Index n) {  // y += a x
  if (a == 1.0) {
    for (Index i = 0; i < n; ++i) y[i] += x[i];
  } else if (a == -1.0) {
    for (Index i = 0; i < n; ++i) y[i] -= x[i];
  } else {
    for (Index i = 0; i < n; ++i) y[i] += a * x[i];
  }
}

GRAINPILE_CLONES void sum(const double* x, const double* y, double* z, Index n) {
  for (Index i = 0; i < n; ++i) z[i] = x[i] + y[i];
}

GRAINPILE_CLONES void diff(const double* x, const double* y, double* z, Index n) {  // x - y
  for (Index i = 0; i < n; ++i) z[i] = x[i] - y[i];
}

GRAINPILE_CLONES void lin1(double a, const double* x, const double* y, double* z, Index n) {
  for (Index i = 0; i < n; ++i) z[i] = a * x[i] + y[i];
}

GRAINPILE_CLONES void lin2(double a, const double* x, const double* y, double* z, Index n) {
  for (Index i = 0; i < n; ++i) z[i] = a * x[i] - y[i];
}

GRAINPILE_CLONES void scaleSum(double a, const double* x, const double* y, double* z, Index n) {
  for (Index i = 0; i < n; ++i) z[i] = a * (x[i] + y[i]);
}

GRAINPILE_CLONES void scaleDiff(double a, const double* x, const double* y, double* z, Index n) {
  for (Index i = 0; i < n; ++i) z[i] = a * (x[i] - y[i]);
}

GRAINPILE_CLONES void linear(double a, const double* x, double b, const double* y, double* z,
                             Index n) {
  for (Index i = 0; i < n; ++i) z[i] = a * x[i] + b * y[i];
}

GRAINPILE_CLONES void scale(double c, const double* x, double* z, Index n) {
  for (Index i = 0; i < n; ++i) z[i] = c * x[i];
}

GRAINPILE_CLONES void scaleBy(double c, double* x, Index n) {
  for (Index i = 0; i < n; ++i) x[i] *= c;
}

void copy(const double* x, double* z, Index n) {
  if (z != x) std::memmove(z, x, n * sizeof(double));
}

GRAINPILE_CLONES void negate(const double* x, double* z, Index n) {
  for (Index i = 0; i < n; ++i) z[i] = -x[i];
}

GRAINPILE_CLONES void fill(double c, double* z, Index n) {
  for (Index i = 0; i < n; ++i) z[i] = c;
}

GRAINPILE_CLONES void prod(const double* x, const double* y, double* z, Index n) {
  for (Index i = 0; i < n; ++i) z[i] = x[i] * y[i];
}

GRAINPILE_CLONES void quotient(const double* x, const double* y, double* z, Index n) {
  for (Index i = 0; i < n; ++i) z[i] = x[i] / y[i];
}

GRAINPILE_CLONES void absolute(const double* x, double* z, Index n) {
  for (Index i = 0; i < n; ++i) z[i] = std::fabs(x[i]);
}

GRAINPILE_CLONES void inverse(const double* x, double* z, Index n) {
  for (Index i = 0; i < n; ++i) z[i] = 1.0 / x[i];
}

GRAINPILE_CLONES void addConst(const double* x, double b, double* z, Index n) {
  for (Index i = 0; i < n; ++i) z[i] = x[i] + b;
}

GRAINPILE_CLONES void compare(double c, const double* x, double* z, Index n) {
  for (Index i = 0; i < n; ++i) z[i] = std::fabs(x[i]) >= c ? 1.0 : 0.0;
}

GRAINPILE_CLONES double maxAbs(const double* x, Index n) {
  double m = 0.0;
  for (Index i = 0; i < n; ++i) {
    const double a = std::fabs(x[i]);
    m = a > m ? a : m;
  }
  return m;
}

/**
 * sum_i (x_i w_i)^2 [over id_i > 0 when masked] in kLanes partial sums: element i goes to
 * sum i mod kLanes, and the partial sums are added pairwise at the end. The order is fixed
 * here, not by the compiler, so every instruction-set version gives the same bits. It
 * differs from the stock serial vector's index-order sum in the last bits (relative
 * difference about 1e-16 sqrt(n), tested); the index-order sum is one chain of dependent
 * additions, about 1 us per 1000 elements, twice per ERKStep step.
 */
constexpr Index kLanes = 16;

template <bool Masked>
[[gnu::always_inline]] inline double weightedSquares(const double* x, const double* w,
                                                     const double* id, Index n) {
  double part[kLanes] = {};
  const Index whole = n - n % kLanes;
  for (Index i = 0; i < whole; i += kLanes) {
#pragma omp simd
    for (Index l = 0; l < kLanes; ++l) {
      const double p = x[i + l] * w[i + l];
      if constexpr (Masked) part[l] += id[i + l] > 0.0 ? p * p : 0.0;
      else part[l] += p * p;
    }
  }
  for (Index l = 0; whole + l < n; ++l) {
    const double p = x[whole + l] * w[whole + l];
    if constexpr (Masked) part[l] += id[whole + l] > 0.0 ? p * p : 0.0;
    else part[l] += p * p;
  }
  for (Index width = kLanes / 2; width > 0; width /= 2) {
    for (Index l = 0; l < width; ++l) part[l] += part[l + width];
  }
  return part[0];
}

/**
 * w = 1 / (rtol |y| + atol) with the stock operations' rounding (N_VAbs, N_VLinearSum,
 * N_VInv) in one pass. @return false if some rtol |y_i| + atol_i <= 0 (or is NaN)
 */
GRAINPILE_CLONES bool errorWeights(double rtol, const double* y, const double* atol, double* w,
                                   Index n) {
  int bad = 0;
#pragma omp simd reduction(| : bad)
  for (Index i = 0; i < n; ++i) {
    const double t = rtol * std::fabs(y[i]) + atol[i];
    bad |= !(t > 0.0);
    w[i] = 1.0 / t;
  }
  return bad == 0;
}

GRAINPILE_CLONES double squares(const double* x, const double* w, Index n) {
  return weightedSquares<false>(x, w, nullptr, n);
}

GRAINPILE_CLONES double squaresMasked(const double* x, const double* w, const double* id, Index n) {
  return weightedSquares<true>(x, w, id, n);
}

/**
 * z = sum_k c_k X_k, per element in the order ((c_0 x_0 + c_1 x_1) + c_2 x_2) + ... (the
 * stock order); `start` is c_0 x_0, x_0 (when c_0 = 1 and z = X_0) or c_0 z (z = X_0).
 * One pass over the elements with all N vectors (N fixed at compile time): z is written once
 * per element, and an element is read before it is written, so z may be any of the X_k.
 */
enum class Start { Product, Keep, ScaleZ };

template <int N>
[[gnu::always_inline]] inline void combinationOf(const double* c, const double* const* x,
                                                 double* z, Index n, Start start) {
  const double* xs[N];
  double cs[N];
  for (int k = 0; k < N; ++k) {
    xs[k] = x[k];
    cs[k] = c[k];
  }
  const double* const x0 = xs[0];
  const double c0 = cs[0];
  if (start == Start::Product) {
#pragma omp simd
    for (Index i = 0; i < n; ++i) {
      double t = c0 * x0[i];
      for (int k = 1; k < N; ++k) t += cs[k] * xs[k][i];
      z[i] = t;
    }
  } else if (start == Start::Keep) {
#pragma omp simd
    for (Index i = 0; i < n; ++i) {
      double t = z[i];
      for (int k = 1; k < N; ++k) t += cs[k] * xs[k][i];
      z[i] = t;
    }
  } else {
#pragma omp simd
    for (Index i = 0; i < n; ++i) {
      double t = z[i] * c0;
      for (int k = 1; k < N; ++k) t += cs[k] * xs[k][i];
      z[i] = t;
    }
  }
}

/// Any nvec >= 3: blocks of kBlock elements in a local buffer, z read and written once each.
[[gnu::always_inline]] inline void combinationBlocked(int nvec, const double* c,
                                                      const double* const* x, double* z,
                                                      Index n, Start start) {
  constexpr Index kBlock = 256;
  double t[kBlock];
  for (Index b = 0; b < n; b += kBlock) {
    const Index m = n - b < kBlock ? n - b : kBlock;
    const double* x0 = x[0] + b;
    if (start == Start::Product) {
      for (Index i = 0; i < m; ++i) t[i] = c[0] * x0[i];
    } else if (start == Start::Keep) {
      for (Index i = 0; i < m; ++i) t[i] = z[b + i];
    } else {
      for (Index i = 0; i < m; ++i) t[i] = z[b + i] * c[0];
    }
    for (int k = 1; k < nvec; ++k) {
      const double ck = c[k];
      const double* xk = x[k] + b;
      for (Index i = 0; i < m; ++i) t[i] += ck * xk[i];
    }
    for (Index i = 0; i < m; ++i) z[b + i] = t[i];
  }
}

GRAINPILE_CLONES void combination(int nvec, const double* c, const double* const* x, double* z,
                                  Index n, Start start) {
  switch (nvec) {
    case 2: return combinationOf<2>(c, x, z, n, start);
    case 3: return combinationOf<3>(c, x, z, n, start);
    case 4: return combinationOf<4>(c, x, z, n, start);
    case 5: return combinationOf<5>(c, x, z, n, start);
    case 6: return combinationOf<6>(c, x, z, n, start);
    case 7: return combinationOf<7>(c, x, z, n, start);
    case 8: return combinationOf<8>(c, x, z, n, start);
    case 9: return combinationOf<9>(c, x, z, n, start);
    case 10: return combinationOf<10>(c, x, z, n, start);
    default: return combinationBlocked(nvec, c, x, z, n, start);
  }
}

}  // namespace grainpile::integrate::vector_kernels

namespace grainpile::integrate::detail {

namespace {

namespace k = vector_kernels;

double* data(N_Vector v) { return NV_DATA_S(v); }
std::size_t length(N_Vector v) { return static_cast<std::size_t>(NV_LENGTH_S(v)); }

// The case analysis of the stock N_VLinearSum_Serial, so that each case rounds as it does.
void linearSum(double a, N_Vector x, double b, N_Vector y, N_Vector z) {
  const std::size_t n = length(x);
  double *xd = data(x), *yd = data(y), *zd = data(z);
  if (b == 1.0 && z == y) return k::axpy(a, xd, yd, n);
  if (a == 1.0 && z == x) return k::axpy(b, yd, xd, n);
  if (a == 1.0 && b == 1.0) return k::sum(xd, yd, zd, n);
  if (a == 1.0 && b == -1.0) return k::diff(xd, yd, zd, n);
  if (a == -1.0 && b == 1.0) return k::diff(yd, xd, zd, n);
  if (a == 1.0) return k::lin1(b, yd, xd, zd, n);
  if (b == 1.0) return k::lin1(a, xd, yd, zd, n);
  if (a == -1.0) return k::lin2(b, yd, xd, zd, n);
  if (b == -1.0) return k::lin2(a, xd, yd, zd, n);
  if (a == b) return k::scaleSum(a, xd, yd, zd, n);
  if (a == -b) return k::scaleDiff(a, xd, yd, zd, n);
  k::linear(a, xd, b, yd, zd, n);
}

void scale(double c, N_Vector x, N_Vector z) {
  const std::size_t n = length(x);
  if (z == x) return k::scaleBy(c, data(x), n);
  if (c == 1.0) return k::copy(data(x), data(z), n);
  if (c == -1.0) return k::negate(data(x), data(z), n);
  k::scale(c, data(x), data(z), n);
}

void constant(double c, N_Vector z) { k::fill(c, data(z), length(z)); }
void prod(N_Vector x, N_Vector y, N_Vector z) { k::prod(data(x), data(y), data(z), length(x)); }
void div(N_Vector x, N_Vector y, N_Vector z) { k::quotient(data(x), data(y), data(z), length(x)); }
void abs(N_Vector x, N_Vector z) { k::absolute(data(x), data(z), length(x)); }
void inv(N_Vector x, N_Vector z) { k::inverse(data(x), data(z), length(x)); }
void addConst(N_Vector x, double b, N_Vector z) { k::addConst(data(x), b, data(z), length(x)); }
void compare(double c, N_Vector x, N_Vector z) { k::compare(c, data(x), data(z), length(x)); }
double maxNorm(N_Vector x) { return k::maxAbs(data(x), length(x)); }

double wrmsNorm(N_Vector x, N_Vector w) {
  return std::sqrt(k::squares(data(x), data(w), length(x)) / double(length(x)));
}
double wrmsNormMask(N_Vector x, N_Vector w, N_Vector id) {
  return std::sqrt(k::squaresMasked(data(x), data(w), data(id), length(x)) / double(length(x)));
}
double wsqrSum(N_Vector x, N_Vector w) { return k::squares(data(x), data(w), length(x)); }
double wsqrSumMask(N_Vector x, N_Vector w, N_Vector id) {
  return k::squaresMasked(data(x), data(w), data(id), length(x));
}
double wl2Norm(N_Vector x, N_Vector w) { return std::sqrt(k::squares(data(x), data(w), length(x))); }

int linearCombination(int nvec, double* c, N_Vector* X, N_Vector z) {
  if (nvec < 1) return -1;
  if (nvec == 1) {
    scale(c[0], X[0], z);
    return 0;
  }
  if (nvec == 2) {
    linearSum(c[0], X[0], c[1], X[1], z);
    return 0;
  }
  constexpr int kMax = 32;
  if (nvec > kMax) return N_VLinearCombination_Serial(nvec, c, X, z);
  // Terms after the first with a zero coefficient are dropped (ERKStep passes the zeros of
  // its tables, 4 of 50 vector reads per Dormand-Prince step): adding 0 x_k leaves every
  // finite sum as it is, up to the sign of a zero.
  const double* x[kMax];
  double cs[kMax];
  int m = 0;
  for (int i = 0; i < nvec; ++i) {
    if (i > 0 && c[i] == 0.0) continue;
    x[m] = data(X[i]);
    cs[m++] = c[i];
  }
  const k::Start start = X[0] != z ? k::Start::Product : c[0] == 1.0 ? k::Start::Keep
                                                                      : k::Start::ScaleZ;
  if (m == 1 && start == k::Start::Keep) return 0;
  k::combination(m, cs, x, data(z), length(z), start);
  return 0;
}

int scaleAddMulti(int nvec, double* a, N_Vector x, N_Vector* Y, N_Vector* Z) {
  if (nvec < 1) return -1;
  if (nvec == 1) {
    linearSum(a[0], x, 1.0, Y[0], Z[0]);
    return 0;
  }
  const std::size_t n = length(x);
  const double* xd = data(x);
  for (int i = 0; i < nvec; ++i) {
    if (Y == Z) k::axpy(a[i], xd, data(Y[i]), n);  // the stock y += a x, a = 1 included
    else k::lin1(a[i], xd, data(Y[i]), data(Z[i]), n);
  }
  return 0;
}

int linearSumVectorArray(int nvec, double a, N_Vector* X, double b, N_Vector* Y, N_Vector* Z) {
  if (nvec < 1) return -1;
  for (int i = 0; i < nvec; ++i) linearSum(a, X[i], b, Y[i], Z[i]);
  return 0;
}

int scaleVectorArray(int nvec, double* c, N_Vector* X, N_Vector* Z) {
  if (nvec < 1) return -1;
  for (int i = 0; i < nvec; ++i) {
    if (nvec == 1) scale(c[i], X[i], Z[i]);
    else if (X == Z) k::scaleBy(c[i], data(X[i]), length(X[i]));
    else k::scale(c[i], data(X[i]), data(Z[i]), length(X[i]));
  }
  return 0;
}

int constVectorArray(int nvec, double c, N_Vector* Z) {
  if (nvec < 1) return -1;
  for (int i = 0; i < nvec; ++i) constant(c, Z[i]);
  return 0;
}

int wrmsNormVectorArray(int nvec, N_Vector* X, N_Vector* W, double* norms) {
  if (nvec < 1) return -1;
  for (int i = 0; i < nvec; ++i) norms[i] = wrmsNorm(X[i], W[i]);
  return 0;
}

}  // namespace

bool errorWeights(double rtol, N_Vector y, const double* atol, N_Vector w) {
  return k::errorWeights(rtol, data(y), atol, data(w), length(y));
}

void installVectorOps(N_Vector v) {
  N_VEnableFusedOps_Serial(v, SUNTRUE);  // stock fused operations for those not replaced
  N_Vector_Ops ops = v->ops;
  ops->nvlinearsum = linearSum;
  ops->nvconst = constant;
  ops->nvprod = prod;
  ops->nvdiv = div;
  ops->nvscale = scale;
  ops->nvabs = abs;
  ops->nvinv = inv;
  ops->nvaddconst = addConst;
  ops->nvmaxnorm = maxNorm;
  ops->nvmaxnormlocal = maxNorm;
  ops->nvwrmsnorm = wrmsNorm;
  ops->nvwrmsnormmask = wrmsNormMask;
  ops->nvwsqrsumlocal = wsqrSum;
  ops->nvwsqrsummasklocal = wsqrSumMask;
  ops->nvwl2norm = wl2Norm;
  ops->nvcompare = compare;
  ops->nvlinearcombination = linearCombination;
  ops->nvscaleaddmulti = scaleAddMulti;
  ops->nvlinearsumvectorarray = linearSumVectorArray;
  ops->nvscalevectorarray = scaleVectorArray;
  ops->nvconstvectorarray = constVectorArray;
  ops->nvwrmsnormvectorarray = wrmsNormVectorArray;
}

}  // namespace grainpile::integrate::detail
