#pragma once
// Solid-mechanics pair loop and per-particle stages (internal to solver/). The constitutive laws
// live in deflect/solver/materials/; these functions only iterate.
#include "deflect/solver/hydro.hpp"
#include "deflect/solver/kernel.hpp"
#include "deflect/solver/materials/material.hpp"
#include "deflect/solver/materials/stages.hpp"
#include "deflect/solver/neighbours.hpp"
#include "deflect/solver/pair_loop.hpp"
#include "deflect/solver/particles.hpp"
#include "deflect/solver/simulation.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <span>

namespace deflect::solver::solid {

using Matrix3 = Eigen::Matrix3d;
using deflect::solver::to_matrix;
using deflect::solver::to_sym;
using deflect::solver::von_mises;

/// Momentum, energy and continuity with the full stress sigma = S - P I, pair damage coupling,
/// Monaghan-Gingold viscosity and the optional Gray-Monaghan-Swift artificial stress, plus the
/// velocity gradient -sum_j V_j v_ij (x) grad W_ij and its correction matrix. Pairwise symmetric:
/// momentum and total energy are conserved by the semi-discrete equations.
/// Reads position, velocity, mass, h, density, pressure, sound speed, deviatoric stress, damage
/// (owned and ghosts); writes acceleration, energy rate, density rate, velocity divergence, max
/// viscous signal and velocity gradient of owned particles (of the active ones only, when `active`
/// selects some).
/// batched (default): the pair terms several pairs per instruction (pair/solid_pair_batch.hpp);
/// scalar: one pair at a time through pair::solid_pair, the reference (and the path of the
/// artificial stress, which the batched kernel does not carry).
enum class SolidPairEngine { batched, scalar };

PairCounts solid_derivatives(ParticleStore& store, const PairList& pairs, const Kernel& kernel,
                             const NumericsConfig& numerics, ActiveParticles active = {},
                             PairExchange* exchange = nullptr, SolidPairEngine engine = SolidPairEngine::batched);

}  // namespace deflect::solver::solid
