// Candidate test of the cell pair search: the scalar reference and its AVX2 / AVX-512F forms.
//
// The squared distance is (dx^2 + dy^2) + dz^2 with separate roundings (this unit is compiled with
// -ffp-contract=off, solver/CMakeLists.txt), as Eigen's squaredNorm and the brute-force reference
// compute it, and the radius is max(R_i, R_j) exactly, so that every variant decides a pair at the
// cut-off the same way and the list does not depend on the host.
//
// The vector forms test 4 or 8 candidates per instruction and pack the partners' indices with a
// compress (AVX-512F) or a byte shuffle from a 16-entry table (AVX2), stored a whole vector at a
// time (kCollectSlack). The compress is the register form: the memory form is microcoded and slow
// on some processors.
#include "neighbour_candidates.hpp"

#include <immintrin.h>

#include <algorithm>
#include <array>

namespace deflect::solver::detail {

namespace {

std::size_t collect_scalar(const Candidate& p, const double* x, const double* y, const double* z, const double* reach,
                           const std::uint32_t* members, std::uint32_t begin, std::uint32_t end, std::uint32_t* out,
                           std::size_t found) {
  // Every candidate is stored and the count advances only for a partner: whether a candidate is
  // inside is a coin toss the branch predictor loses.
  for (std::uint32_t b = begin; b < end; ++b) {
    const double dx = p.x - x[b], dy = p.y - y[b], dz = p.z - z[b];
    const double r2 = dx * dx + dy * dy + dz * dz;
    const double radius = std::max(p.reach, reach[b]);
    out[found] = members[b];
    found += r2 < radius * radius;
  }
  return found;
}

/// For each 4-bit mask, the byte shuffle that moves the selected 32-bit lanes to the front.
constexpr std::array<std::array<std::uint8_t, 16>, 16> kPackTable = [] {
  std::array<std::array<std::uint8_t, 16>, 16> table{};
  for (unsigned mask = 0; mask < 16; ++mask) {
    unsigned to = 0;
    for (unsigned lane = 0; lane < 4; ++lane) {
      if ((mask >> lane & 1u) == 0) continue;
      for (unsigned byte = 0; byte < 4; ++byte) table[mask][4 * to + byte] = static_cast<std::uint8_t>(4 * lane + byte);
      ++to;
    }
    for (unsigned slot = 4 * to; slot < 16; ++slot) table[mask][slot] = 0x80;  // zero the rest
  }
  return table;
}();

__attribute__((target("avx2"))) std::size_t collect_avx2(const Candidate& p, const double* x, const double* y,
                                                          const double* z, const double* reach,
                                                          const std::uint32_t* members, std::uint32_t begin,
                                                          std::uint32_t end, std::uint32_t* out, std::size_t found) {
  const __m256d px = _mm256_set1_pd(p.x), py = _mm256_set1_pd(p.y), pz = _mm256_set1_pd(p.z);
  const __m256d pr = _mm256_set1_pd(p.reach);
  std::uint32_t b = begin;
  for (; b + 4 <= end; b += 4) {
    const __m256d dx = _mm256_sub_pd(px, _mm256_loadu_pd(x + b));
    const __m256d dy = _mm256_sub_pd(py, _mm256_loadu_pd(y + b));
    const __m256d dz = _mm256_sub_pd(pz, _mm256_loadu_pd(z + b));
    const __m256d r2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
    const __m256d radius = _mm256_max_pd(pr, _mm256_loadu_pd(reach + b));
    const int mask = _mm256_movemask_pd(_mm256_cmp_pd(r2, _mm256_mul_pd(radius, radius), _CMP_LT_OQ));
    const __m128i index = _mm_loadu_si128(reinterpret_cast<const __m128i*>(members + b));
    const __m128i shuffle = _mm_loadu_si128(reinterpret_cast<const __m128i*>(kPackTable[static_cast<unsigned>(mask)].data()));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + found), _mm_shuffle_epi8(index, shuffle));
    found += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(mask)));
  }
  return collect_scalar(p, x, y, z, reach, members, b, end, out, found);
}

__attribute__((target("avx512f"))) inline __mmask8 inside8(const __m512d& px, const __m512d& py, const __m512d& pz,
                                                           const __m512d& pr, const double* x, const double* y,
                                                           const double* z, const double* reach) {
  const __m512d dx = _mm512_sub_pd(px, _mm512_loadu_pd(x));
  const __m512d dy = _mm512_sub_pd(py, _mm512_loadu_pd(y));
  const __m512d dz = _mm512_sub_pd(pz, _mm512_loadu_pd(z));
  const __m512d r2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
  // max(R_i, R_j) as std::max forms it, (R_i < R_j) ? R_j : R_i (GCC 12's _mm512_max_pd trips -Wmaybe-uninitialized).
  const __m512d partner = _mm512_loadu_pd(reach);
  const __m512d radius = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(pr, partner, _CMP_LT_OQ), pr, partner);
  return _mm512_cmp_pd_mask(r2, _mm512_mul_pd(radius, radius), _CMP_LT_OQ);
}

__attribute__((target("avx512f"))) std::size_t collect_avx512(const Candidate& p, const double* x, const double* y,
                                                              const double* z, const double* reach,
                                                              const std::uint32_t* members, std::uint32_t begin,
                                                              std::uint32_t end, std::uint32_t* out, std::size_t found) {
  const __m512d px = _mm512_set1_pd(p.x), py = _mm512_set1_pd(p.y), pz = _mm512_set1_pd(p.z);
  const __m512d pr = _mm512_set1_pd(p.reach);
  std::uint32_t b = begin;
  for (; b + 16 <= end; b += 16) {
    const unsigned low = inside8(px, py, pz, pr, x + b, y + b, z + b, reach + b);
    const unsigned high = inside8(px, py, pz, pr, x + b + 8, y + b + 8, z + b + 8, reach + b + 8);
    const __mmask16 mask = static_cast<__mmask16>(low | high << 8);
    const __m512i index = _mm512_loadu_si512(members + b);
    _mm512_storeu_si512(out + found, _mm512_maskz_compress_epi32(mask, index));
    found += static_cast<std::size_t>(__builtin_popcount(mask));
  }
  if (b + 8 <= end) {
    const __mmask16 mask = inside8(px, py, pz, pr, x + b, y + b, z + b, reach + b);
    const __m512i index = _mm512_maskz_loadu_epi32(0x00ff, members + b);
    _mm512_mask_storeu_epi32(out + found, 0x00ff, _mm512_maskz_compress_epi32(mask, index));
    found += static_cast<std::size_t>(__builtin_popcount(mask));
    b += 8;
  }
  return collect_scalar(p, x, y, z, reach, members, b, end, out, found);
}

}  // namespace

std::size_t collect_partners(pair::SimdLevel level, const Candidate& probe, const double* x, const double* y,
                             const double* z, const double* reach, const std::uint32_t* members, std::uint32_t begin,
                             std::uint32_t end, std::uint32_t* out, std::size_t found) {
  switch (level) {
    case pair::SimdLevel::avx512: return collect_avx512(probe, x, y, z, reach, members, begin, end, out, found);
    case pair::SimdLevel::avx2: return collect_avx2(probe, x, y, z, reach, members, begin, end, out, found);
    case pair::SimdLevel::sse2: break;
  }
  return collect_scalar(probe, x, y, z, reach, members, begin, end, out, found);
}

}  // namespace deflect::solver::detail
