#pragma once
// The "numerics" section of a problem or run config: kernel, smoothing length, time step,
// viscosity, pair search and the solid-mechanics switches. Its own header, so that code that
// reads or writes the numerics (configs, checkpoints, the campaign) does not pull in the solver.
#include "deflect/solver/config.hpp"
#include "deflect/solver/kernel.hpp"

#include <nlohmann/json.hpp>

namespace deflect::solver {

/// Which signal speed drives the artificial conductivity.
enum class ConductivitySignal {
  pressure,  // v_sig^u = sqrt(|P_i - P_j| / rhobar) (Price 2008): acts wherever P jumps
  velocity,  // v_sig^u = |v_ij . r_hat_ij| (Wadsley et al. 2008; Price et al. 2018): acts where the flow is sheared or compressed
};

/// Artificial conductivity of thermal energy (Price 2008, eq. 28 with his v_sig^u):
///   (du_i/dt)_cond = sum_j (m_j / rhobar_ij) alpha_u v_sig^u (u_i - u_j) r_hat_ij . grad_i W_ij,
/// antisymmetric in i <-> j, so sum_i m_i (du_i/dt)_cond = 0 pair by pair: total energy is kept.
/// It diffuses the excess entropy a shock deposits where it forms (the "wall heating" of Noh's
/// problem), with diffusivity ~ (2/3) alpha_u v_sig^u <r>_W. alpha_u = 0 switches it off.
struct ConductivityParameters {
  double alpha = 0.0;  // alpha_u [1]; Price (2008) uses 1 with the pressure signal
  ConductivitySignal signal = ConductivitySignal::pressure;
};

/// Monaghan–Gingold artificial viscosity with h defined as in kernel.hpp (support = extent * h):
/// mu_ij = h_ij v_ij.r_ij / (r_ij^2 + eps h_ij^2) when v_ij.r_ij < 0, else 0;
/// Pi_ij = (-C_l cbar mu_ij + C_q mu_ij^2) / rhobar.
struct ViscosityParameters {
  double linear = 1.0;     // C_l (Monaghan's alpha); the paper's Spheral runs used 1.5 with their h
  double quadratic = 2.0;  // C_q (Monaghan's beta); the paper used 0.75
  double epsilon = 0.01;   // softening of mu near r = 0
  ConductivityParameters conductivity;  // the thermal twin of the viscosity (off by default)
  /// Slope-limited linear reconstruction of the velocities to the pair's midpoint before mu_ij is
  /// formed (Christensen 1990; Frontiere, Raskin & Owen 2017; Rosswog 2020, MAGMA2). In a smooth
  /// flow - also a smooth *converging* one such as Noh's inflow, where plain Monaghan-Gingold
  /// viscosity heats the cold gas ahead of the shock - the reconstructed velocities agree to second
  /// order and mu_ij ~ 0; at a shock the limiter drops the reconstruction and the full viscosity
  /// acts. Needs the velocity gradient of every particle, ghosts included (velocity_gradients()).
  bool reconstruction = false;
};

enum class DensityMode { continuity, summation };

/// Gray, Monaghan & Swift (2001) artificial stress against the tensile instability: each
/// particle's tensile principal stresses give R = -epsilon sigma_tensile / rho^2 (rotated back), and
/// a pair adds (R_i + R_j) f^n with f = W(r) / W(dp), dp = h / nodes_per_h the particle spacing.
struct ArtificialStressParameters {
  double epsilon = 0.0;   // [1] 0 switches it off; GMS use 0.2-0.3
  double exponent = 4.0;  // [1] n
};

/// How the deviatoric stress rate is made objective.
enum class StressRotation {
  jaumann,  // dS/dt = 2 G dev(eps_dot) + Omega S - S Omega
  none,     // dS/dt = 2 G dev(eps_dot): for comparison with codes that drop the rotation terms
};

/// Individual time steps (docs/solver.md, "Time bins"): each particle steps dt_base / 2^k with its
/// own bin k in [0, max_bins]. 0 bins is the single global step of every particle.
struct TimeBinParameters {
  int max_bins = 0;      // [1] finest bin; 0 = one global time step
  int limiter_bins = 1;  // [1] no particle more than this many bins coarser than a neighbour (docs/solver.md: 1 beats 2)
};

struct NumericsConfig {
  KernelType kernel = KernelType::cubic_spline;
  double nodes_per_h = 1.2;          // h = nodes_per_h * (m/rho)^(1/3); cubic: ~57 neighbours
  DensityMode density = DensityMode::continuity;
  double cfl = 0.25;                 // Courant factor
  double max_dt_growth = 2.0;        // per step
  double max_h_ratio = 1.25;         // per step
  double h_min = 0.0;                // [m]
  double h_max = 1e300;              // [m]
  double dt_collapse_ratio = 1e-9;   // dt below this fraction of the largest dt so far is a failure
  // [1] total (kinetic + internal) energy above this multiple of its initial value is a failure:
  // nothing in the equations adds energy, so growth means a numerical blow-up (docs/solver.md).
  double max_energy_growth = 2.0;
  int rebalance_interval = 20;       // steps between re-partitions
  // [1] pair-search skin as a fraction of the kernel support: the pair list and the halo are
  // searched out to (1 + skin) extent max(h) and reused until a particle may have used up its
  // share (docs/solver.md, "Pair search"); 0 rebuilds both every derivative evaluation.
  double neighbour_skin = 0.15;
  // Evaluate a pair of particles on two ranks once, on one of them, and send the other member's
  // sums back to its rank (docs/solver.md, "Ranks"); false: both ranks evaluate it. Off with time
  // bins.
  bool newton_across_ranks = true;
  ViscosityParameters viscosity;
  // Solid mechanics (used only when some material has strength, damage or porosity).
  ArtificialStressParameters artificial_stress;
  StressRotation stress_rotation = StressRotation::jaumann;
  bool correct_velocity_gradient = true;  // apply the linear correction matrix M_i where det M_i > 0.1
  // Continuity density of a solid-run particle is kept >= this fraction of its material's reference
  // density: a particle torn off at hypervelocity can otherwise integrate rho through zero.
  double min_density_fraction = 1e-3;
  TimeBinParameters time_bins;
};

/// Reads {"kernel", "nodes_per_h", "density", "cfl", "viscosity": {"linear","quadratic"}, ...}.
NumericsConfig numerics_from_json(ConfigSection section);
nlohmann::json to_json(const NumericsConfig& numerics);

}  // namespace deflect::solver
