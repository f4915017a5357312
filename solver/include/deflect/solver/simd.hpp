#pragma once
// The vector instruction sets the solver's batch kernels (the pair batches, the pair search's
// candidate test) are compiled for, picked at run time so that one generic x86-64 binary uses the
// host's vector units. Every level computes the same values (each kernel's unit says how).
namespace deflect::solver::pair {

enum class SimdLevel { sse2, avx2, avx512 };

const char* simd_level_name(SimdLevel level);
/// Whether this host's processor (and OS) runs `level`.
bool simd_level_supported(SimdLevel level);
/// The widest level this host runs; DEFLECT_SIMD=sse2|avx2|avx512 caps it (never raises it).
SimdLevel best_simd_level();

}  // namespace deflect::solver::pair
