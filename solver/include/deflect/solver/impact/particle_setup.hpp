#pragma once
// The initial particles of an impact: the target filled with graded resolution around the impact
// point, and the impactor sphere.
//
// Target ("shells" layout): a central particle half a spacing below the impact point (along the
// inward normal), then spherical shells around it
// whose thickness grows by `shell_ratio` per shell (Delta_k = min(Delta_0 r^k, max_spacing)); shell
// k holds round(V_shell / Delta_k^3) points on a Fibonacci (equal-area) spiral, turned by a
// rotation drawn from the shell index so neighbouring shells do not line up. Each candidate owns
// V_shell / N_k of space, so the candidates partition space exactly; those inside the shape are
// kept, with mass rho_bulk * cell volume, h = nodes_per_h * cell^(1/3), rho = rho_solid (1 - phi).
// "lattice": a cubic lattice of spacing Delta_0 through that point (shell_ratio 1).
// Impactor: a cubic lattice of spacing radius / particles_per_radius cut to the sphere, masses
// equal and summing to the configured mass.
//
// Every rank enumerates all candidates (cheap: one inside test each) and keeps a contiguous slice
// of the accepted ones, so global ids 0..N-1 (target first, then impactor) and every count and sum
// below are the same on every rank and do not depend on the number of ranks.
#include "deflect/solver/impact/setup.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace deflect::solver::impact {

/// What the target material contributes to the set-up (from its EOS and porosity model).
struct TargetMaterialState {
  double solid_density_kg_m3 = 0.0;  // rho_solid (the EOS reference density)
  double porosity = 0.0;             // phi0
  double specific_energy_J_kg = 0.0;
  double bulk_density() const { return solid_density_kg_m3 * (1.0 - porosity); }
};

struct SetupSummary {
  std::size_t target_particles = 0;
  std::size_t impactor_particles = 0;
  std::size_t target_candidates = 0;  // enumerated (inside or not)
  int shells = 0;                     // spherical shells, counting the central cell
  double min_spacing_m = 0.0, max_spacing_m = 0.0;  // of the kept target particles
  double target_mass_kg = 0.0;           // as built (after normalisation, if asked)
  double raw_target_mass_kg = 0.0;       // sum of rho_bulk * cell volume before any normalisation
  double expected_target_mass_kg = 0.0;  // V rho_solid (1 - phi), V the mesh volume
  double impactor_mass_kg = 0.0;
  double impactor_lattice_spacing_m = 0.0;
  double impactor_particles_per_radius = 0.0;  // radius / lattice spacing
  double target_particles_per_impactor_radius = 0.0;  // radius / Delta_0
  // The finest target particle's mass over an impactor particle's: far above ~50 a resolved
  // impactor's particles get blown apart among the heavy target ones (docs/impact.md, "Resolution
  // ladder" section 4), and the set-up says so in `notes`.
  double target_to_impactor_particle_mass = 0.0;
  double build_seconds = 0.0;
  std::vector<std::string> notes;  // e.g. under-resolution accepted by allow_under_resolved
  double raw_mass_ratio() const { return raw_target_mass_kg / expected_target_mass_kg; }
};
nlohmann::json to_json(const SetupSummary& summary);

/// This rank's share (`rank` of `n_ranks`) of the initial particles. Sets position, velocity,
/// mass, h, density, specific energy, material id, global id, damage (0) and distension
/// (1/(1 - phi) in the target, 1 in the impactor); the half-step copies equal the full ones.
/// Throws std::invalid_argument when no candidate falls inside the shape.
ParticleStore build_initial_particles(const ImpactSetup& setup, const TargetMaterialState& target,
                                      double nodes_per_h, int rank, int n_ranks, SetupSummary* summary = nullptr);

/// Spacing of shell k for the given resolution (Delta_0 r^k capped), and the candidate layout as
/// (position, cell volume) pairs, for tests and tools. `max_radius_m` bounds the shells.
struct Candidate {
  Vec3 position;
  double cell_volume_m3;
};
std::vector<Candidate> shell_candidates(const Vec3& centre, const ResolutionConfig& resolution, double max_radius_m,
                                        int* shells = nullptr);

}  // namespace deflect::solver::impact
