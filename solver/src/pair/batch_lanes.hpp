#pragma once
// What the batch pair kernels share (solid/solid_pair_batch.cpp, pair/gas_pair_batch.cpp): the
// geometry and cut-off pass, the per-instruction-set dispatch and the vector adds of the scatters.
// Included only by units built with -ffp-contract=off -fno-math-errno -fno-trapping-math
// (solver/CMakeLists.txt), whose lanes must round as the scalar reference does.
#include "deflect/solver/kernel.hpp"
#include "deflect/solver/pair/solid_pair_batch.hpp"

#include <cstddef>
#include <cstring>
#include <type_traits>

namespace deflect::solver::pair::lanes {

/// The engine's geometry and cut-off (pair_loop.hpp for_each_pair) for every slot of `b`: r_ij,
/// r2 = (rx^2 + ry^2) + rz^2 as Eigen's squaredNorm forms it, h_ij, and the flags
/// r < extent max(h_i, h_j) and r < extent h_ij, for the slots' members as listed (listed_i, listed_j).
/// Side has x, y, z, h; Batch the slot arrays.
/// With OneFirst, every slot's first member is slot 0's (Batch::one_first): its side is read once.
template <class W, bool OneFirst, class Side, class Batch>
[[gnu::always_inline]] inline void geometry_of(const Side* __restrict sides, Batch& __restrict b) {
  constexpr double extent = W::extent;
  constexpr double extent2 = extent * extent;
  const std::size_t count = b.count;
  const Side* first = OneFirst ? &sides[b.listed_i[0]] : nullptr;
#pragma omp simd
  for (std::size_t s = 0; s < count; ++s) {
    const Side& p = OneFirst ? *first : sides[b.listed_i[s]];
    const Side& q = sides[b.listed_j[s]];
    const double rx = p.x - q.x, ry = p.y - q.y, rz = p.z - q.z;
    const double r2 = rx * rx + ry * ry + rz * rz;
    const double h_max = p.h > q.h ? p.h : q.h;
    const double reach = extent * h_max;
    const double h_ij = 0.5 * (p.h + q.h);
    b.in_reach[s] = r2 < reach * reach;
    b.in_support[s] = r2 < extent2 * h_ij * h_ij;
    b.rx[s] = rx;
    b.ry[s] = ry;
    b.rz[s] = rz;
    b.r2[s] = r2;
    b.h_ij[s] = h_ij;
  }
}

/// fn(std::true_type{}) where every slot of `b` shares its first member (b.one_first), else
/// fn(std::false_type{}): the lane loops take it as their OneFirst parameter.
template <class Batch, class Fn>
[[gnu::always_inline]] inline void with_one_first(const Batch& b, Fn&& fn) {
  if (b.one_first) {
    fn(std::true_type{});
  } else {
    fn(std::false_type{});
  }
}

template <class W, class Side, class Batch>
[[gnu::always_inline]] inline void geometry(const Side* __restrict sides, Batch& __restrict b) {
  with_one_first(b, [&](auto one) __attribute__((always_inline)) { geometry_of<W, decltype(one)::value>(sides, b); });
}

// One function per instruction set around the same always-inline lane loop (Pass::run<W>); GCC
// vectorises each for its target. Arguments go by reference: by value a vector type would change
// the calling convention between the targets (GCC's -Wpsabi), although everything is inlined.
template <class Pass, class W, class... Args>
void run_sse2(Args&... args) {
  Pass::template run<W>(args...);
}
template <class Pass, class W, class... Args>
__attribute__((target("avx2"))) void run_avx2(Args&... args) {
  Pass::template run<W>(args...);
}
template <class Pass, class W, class... Args>
__attribute__((target("avx512f"))) void run_avx512(Args&... args) {
  Pass::template run<W>(args...);
}

/// Runs Pass::run<TypedKernel>(args...) compiled for `level` (which the host must run).
template <class Pass, class... Args>
void dispatch(KernelType kernel, SimdLevel level, Args&... args) {
  with_kernel(kernel, [&](auto W) {
    using Kernel = decltype(W);
    switch (level) {
      case SimdLevel::avx512: return run_avx512<Pass, Kernel>(args...);
      case SimdLevel::avx2: return run_avx2<Pass, Kernel>(args...);
      case SimdLevel::sse2: break;
    }
    run_sse2<Pass, Kernel>(args...);
  });
}

// GCC vector extensions for the scatters, which each target function lowers to its own width.
using v4d = double __attribute__((vector_size(32)));
using v2d = double __attribute__((vector_size(16)));

/// Adds v to the consecutive doubles of `sums` that start at byte `offset` (a and du; drho and the
/// kernel density): through the struct's bytes, as they span two members.
template <class V, class Sums>
[[gnu::always_inline]] inline void add_into(Sums& sums, std::size_t offset, const V& v) {
  unsigned char* bytes = reinterpret_cast<unsigned char*>(&sums) + offset;
  V sum;
  std::memcpy(&sum, bytes, sizeof sum);
  sum += v;
  std::memcpy(bytes, &sum, sizeof sum);
}

}  // namespace deflect::solver::pair::lanes
