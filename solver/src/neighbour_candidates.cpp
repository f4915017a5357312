// Candidate test of the cell pair search: the scalar reference and its AVX2 / AVX-512F forms.
//
// The squared distance is (dx^2 + dy^2) + dz^2 with separate roundings (this unit is compiled with
// -ffp-contract=off, solver/CMakeLists.txt), as Eigen's squaredNorm and the brute-force reference
// compute it, and the radius is max(R_i, R_j) exactly, so that every variant decides a pair at the
// cut-off the same way and the list does not depend on the host.
//
// The vector forms test 4 or 8 candidates per instruction (the end of a run masked, not left to a
// scalar loop: a cell row holds only ~10-40 candidates) and pack the partners' indices with a
// compress (AVX-512F) or a byte shuffle from a 16-entry table (AVX2), stored a whole vector at a
// time (kCollectSlack). The compress is the register form: the memory form is microcoded and slow
// on some processors. One call takes all the runs of one particle.
#include "neighbour_candidates.hpp"

#include <immintrin.h>

#include <algorithm>
#include <array>

namespace deflect::solver::detail {

namespace {

std::size_t collect_run_scalar(const Candidate& p, const CandidateRun& run, std::uint32_t begin, std::uint32_t* out,
                               std::size_t found) {
  // Every candidate is stored and the count advances only for a partner: whether a candidate is
  // inside is a coin toss the branch predictor loses.
  for (std::uint32_t b = begin; b < run.end; ++b) {
    const double dx = p.x - run.x[b], dy = p.y - run.y[b], dz = p.z - run.z[b];
    const double r2 = dx * dx + dy * dy + dz * dz;
    const double radius = std::max(p.reach, run.reach[b]);
    out[found] = run.members[b];
    found += r2 < radius * radius;
  }
  return found;
}

std::size_t collect_scalar(const Candidate& p, const CandidateRun* runs, std::size_t n_runs, std::uint32_t* out,
                           std::size_t found) {
  for (std::size_t r = 0; r < n_runs; ++r) found = collect_run_scalar(p, runs[r], runs[r].begin, out, found);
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

__attribute__((target("avx2"))) std::size_t collect_avx2(const Candidate& p, const CandidateRun* runs,
                                                          std::size_t n_runs, std::uint32_t* out, std::size_t found) {
  const __m256d px = _mm256_set1_pd(p.x), py = _mm256_set1_pd(p.y), pz = _mm256_set1_pd(p.z);
  const __m256d pr = _mm256_set1_pd(p.reach);
  for (std::size_t r = 0; r < n_runs; ++r) {
    const CandidateRun& run = runs[r];
    std::uint32_t b = run.begin;
    for (; b + 4 <= run.end; b += 4) {
      const __m256d dx = _mm256_sub_pd(px, _mm256_loadu_pd(run.x + b));
      const __m256d dy = _mm256_sub_pd(py, _mm256_loadu_pd(run.y + b));
      const __m256d dz = _mm256_sub_pd(pz, _mm256_loadu_pd(run.z + b));
      const __m256d r2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
      const __m256d partner = _mm256_loadu_pd(run.reach + b);
      // max(R_i, R_j) as std::max forms it: (R_i < R_j) ? R_j : R_i.
      const __m256d radius = _mm256_blendv_pd(pr, partner, _mm256_cmp_pd(pr, partner, _CMP_LT_OQ));
      const int mask = _mm256_movemask_pd(_mm256_cmp_pd(r2, _mm256_mul_pd(radius, radius), _CMP_LT_OQ));
      const __m128i index = _mm_loadu_si128(reinterpret_cast<const __m128i*>(run.members + b));
      const __m128i shuffle = _mm_loadu_si128(reinterpret_cast<const __m128i*>(kPackTable[static_cast<unsigned>(mask)].data()));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(out + found), _mm_shuffle_epi8(index, shuffle));
      found += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(mask)));
    }
    found = collect_run_scalar(p, run, b, out, found);
  }
  return found;
}

__attribute__((target("avx512f"))) std::size_t collect_avx512(const Candidate& p, const CandidateRun* runs,
                                                              std::size_t n_runs, std::uint32_t* out, std::size_t found) {
  const __m512d px = _mm512_set1_pd(p.x), py = _mm512_set1_pd(p.y), pz = _mm512_set1_pd(p.z);
  const __m512d pr = _mm512_set1_pd(p.reach);
  for (std::size_t r = 0; r < n_runs; ++r) {
    const CandidateRun& run = runs[r];
    for (std::uint32_t b = run.begin; b < run.end; b += 8) {
      // The run's last candidates under a mask: the masked-off lanes are neither read nor kept.
      const std::uint32_t left = run.end - b;
      const __mmask8 lanes = left >= 8 ? __mmask8(0xff) : static_cast<__mmask8>((1u << left) - 1u);
      const __m512d dx = _mm512_sub_pd(px, _mm512_maskz_loadu_pd(lanes, run.x + b));
      const __m512d dy = _mm512_sub_pd(py, _mm512_maskz_loadu_pd(lanes, run.y + b));
      const __m512d dz = _mm512_sub_pd(pz, _mm512_maskz_loadu_pd(lanes, run.z + b));
      const __m512d r2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
      const __m512d partner = _mm512_maskz_loadu_pd(lanes, run.reach + b);
      // max(R_i, R_j) as std::max forms it (GCC 12's _mm512_max_pd trips -Wmaybe-uninitialized).
      const __m512d radius = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(pr, partner, _CMP_LT_OQ), pr, partner);
      const __mmask16 inside = _mm512_mask_cmp_pd_mask(lanes, r2, _mm512_mul_pd(radius, radius), _CMP_LT_OQ);
      const __m512i index = _mm512_maskz_loadu_epi32(lanes, run.members + b);
      _mm512_mask_storeu_epi32(out + found, 0x00ff, _mm512_maskz_compress_epi32(inside, index));
      found += static_cast<std::size_t>(__builtin_popcount(inside));
    }
  }
  return found;
}

}  // namespace

std::size_t collect_partners(pair::SimdLevel level, const Candidate& probe, const CandidateRun* runs, std::size_t n_runs,
                             std::uint32_t* out, std::size_t found) {
  switch (level) {
    case pair::SimdLevel::avx512: return collect_avx512(probe, runs, n_runs, out, found);
    case pair::SimdLevel::avx2: return collect_avx2(probe, runs, n_runs, out, found);
    case pair::SimdLevel::sse2: break;
  }
  return collect_scalar(probe, runs, n_runs, out, found);
}

}  // namespace deflect::solver::detail
