#pragma once
/// Helpers shared by the core/ tests: central finite differences and random vectors.
///
/// Central differences have truncation error O(h^2 f''') and round-off O(eps |f| / h); with
/// h ~ 1e-5 both stay near 1e-10 for the O(1) quantities tested here, so tolerances of
/// 1e-6 (relative to the size of the quantity) leave a wide margin and still catch any wrong
/// factor or sign.
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>
#include "core/parallel.h"

#include "core/random.h"
#include "core/types.h"

namespace rt::testing {

/// d/dt of a scalar function, central difference.
inline double CentralDiff(const std::function<double(double)>& f, double t, double h) {
  return (f(t + h) - f(t - h)) / (2.0 * h);
}

/// d/dt of a matrix function, central difference.
inline Mat3 CentralDiffMat(const std::function<Mat3(double)>& f, double t, double h) {
  return (f(t + h) - f(t - h)) / (2.0 * h);
}

/// d/dt of a vector function, central difference.
inline Vec3 CentralDiffVec(const std::function<Vec3(double)>& f, double t, double h) {
  return (f(t + h) - f(t - h)) / (2.0 * h);
}

/// Gradient of a scalar field over the first dim components (the others stay zero).
inline Vec3 FdGradient(const std::function<double(const Vec3&)>& f, const Vec3& x, int dim,
                       double h) {
  Vec3 g = Vec3::Zero();
  for (int k = 0; k < dim; ++k) {
    Vec3 xp = x, xm = x;
    xp[k] += h;
    xm[k] -= h;
    g[k] = (f(xp) - f(xm)) / (2.0 * h);
  }
  return g;
}

/// Jacobian d F / d x of a vector field, column k = dF/dx_k, over the first dim components.
inline Mat3 FdJacobian(const std::function<Vec3(const Vec3&)>& f, const Vec3& x, int dim,
                       double h) {
  Mat3 J = Mat3::Zero();
  for (int k = 0; k < dim; ++k) {
    Vec3 xp = x, xm = x;
    xp[k] += h;
    xm[k] -= h;
    J.col(k) = (f(xp) - f(xm)) / (2.0 * h);
  }
  return J;
}

/// Uniform random vector in [lo, hi)^dim (z = 0 in 2D).
inline Vec3 RandomVec(SplitMix64& rng, double lo, double hi, int dim) {
  Vec3 v = Vec3::Zero();
  for (int k = 0; k < dim; ++k) v[k] = rng.Uniform(lo, hi);
  return v;
}

/// Max-abs norm of a difference, scaled by max(1, |reference|): a relative-or-absolute error.
inline double RelErr(const Mat3& value, const Mat3& reference) {
  return (value - reference).cwiseAbs().maxCoeff() / std::max(1.0, reference.cwiseAbs().maxCoeff());
}
inline double RelErr(const Vec3& value, const Vec3& reference) {
  return (value - reference).cwiseAbs().maxCoeff() / std::max(1.0, reference.cwiseAbs().maxCoeff());
}
inline double RelErr(double value, double reference) {
  return std::abs(value - reference) / std::max(1.0, std::abs(reference));
}

}  // namespace rt::testing

namespace rt::test {

/// A ParallelFor that runs [0, n) in `chunks` uneven pieces, last piece first, on the calling
/// thread: any result that depends on how a loop is split or ordered shows up against SerialFor.
inline ParallelFor ChunkedFor(int chunks) {
  // the chunk count travels in the context pointer (a ParallelFor holds no state of its own)
  return ParallelFor{
      reinterpret_cast<void*>(static_cast<std::intptr_t>(chunks)),
      [](void* context, int n, RangeBody body) {
        const int parts = static_cast<int>(reinterpret_cast<std::intptr_t>(context));
        std::vector<int> bounds{0};
        for (int k = 1; k < parts; ++k)
          bounds.push_back(static_cast<int>(static_cast<long>(n) * k * k / (parts * parts)));
        bounds.push_back(n);
        for (int k = parts - 1; k >= 0; --k)
          if (bounds[k] < bounds[k + 1]) body(bounds[k], bounds[k + 1]);
      }};
}

}  // namespace rt::test
