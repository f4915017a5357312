#include "deflect/solver/impact/particle_setup.hpp"

#include <Eigen/Geometry>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>

namespace deflect::solver::impact {

namespace {

// Measured on the resolution ladder (strong-dense target): 45:1 (0.5 m) runs, 362:1 (1 m) blows up.
constexpr double kMaxSafeParticleMassRatio = 50.0;

std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}
double unit_random(std::uint64_t& state) { return static_cast<double>(splitmix64(state) >> 11) * 0x1.0p-53; }

// A uniformly distributed rotation drawn from the shell index (Shoemake's method), portable
// across standard libraries (no std distributions).
Eigen::Matrix3d shell_rotation(int shell) {
  std::uint64_t state = 0x5eed0000ull + static_cast<std::uint64_t>(shell);
  const double u1 = unit_random(state), u2 = unit_random(state), u3 = unit_random(state);
  const double two_pi = 2.0 * std::numbers::pi;
  const Eigen::Quaterniond q(std::sqrt(u1) * std::cos(two_pi * u3), std::sqrt(1 - u1) * std::sin(two_pi * u2),
                             std::sqrt(1 - u1) * std::cos(two_pi * u2), std::sqrt(u1) * std::sin(two_pi * u3));
  return q.normalized().toRotationMatrix();
}

// Calls visit(position, cell_volume) for every shell candidate around `centre`, in a fixed order.
template <class Visit>
int for_each_shell_candidate(const Vec3& centre, const ResolutionConfig& resolution, double max_radius, Visit&& visit) {
  const double d0 = resolution.spacing_at_impact_m;
  const double golden_angle = std::numbers::pi * (3.0 - std::sqrt(5.0));
  // Central ball of volume d0^3 around the single central particle.
  double inner = std::cbrt(3.0 / (4.0 * std::numbers::pi)) * d0;
  visit(centre, d0 * d0 * d0);
  int shell = 1;
  double spacing = d0;
  for (; inner < max_radius; ++shell) {
    spacing = std::min(spacing * resolution.shell_ratio, resolution.max_spacing_m);
    const double outer = inner + spacing;
    const double shell_volume = 4.0 / 3.0 * std::numbers::pi * (outer * outer * outer - inner * inner * inner);
    const long n = std::max(1L, std::lround(shell_volume / (spacing * spacing * spacing)));
    const double cell = shell_volume / static_cast<double>(n);
    const double radius = std::cbrt(0.5 * (inner * inner * inner + outer * outer * outer));
    const Eigen::Matrix3d turn = shell_rotation(shell);
    for (long i = 0; i < n; ++i) {
      const double z = 1.0 - (2.0 * static_cast<double>(i) + 1.0) / static_cast<double>(n);
      const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
      const double phi = golden_angle * static_cast<double>(i);
      visit(Vec3(centre + radius * (turn * Vec3(r * std::cos(phi), r * std::sin(phi), z))), cell);
    }
    inner = outer;
  }
  return shell;
}

// Calls visit(position, cell_volume) for every target candidate of the set-up's layout.
template <class Visit>
int for_each_target_candidate(const ImpactSetup& setup, Visit&& visit) {
  const ImpactGeometry& g = setup.geometry;
  const ResolutionConfig& resolution = setup.problem.resolution;
  // The layout is centred half a spacing below the impact point, so the first layer of particles
  // sits at the centre of its cell under the surface, not on it.
  const Vec3 centre = g.impact_point + 0.5 * resolution.spacing_at_impact_m * g.inward_normal;
  if (resolution.layout == Layout::lattice) {
    const double d = resolution.spacing_at_impact_m;
    const Vec3 lo = (g.properties.bbox_lower - centre) / d;
    const Vec3 hi = (g.properties.bbox_upper - centre) / d;
    const auto i0 = static_cast<long>(std::floor(lo.x())), i1 = static_cast<long>(std::ceil(hi.x()));
    const auto j0 = static_cast<long>(std::floor(lo.y())), j1 = static_cast<long>(std::ceil(hi.y()));
    const auto k0 = static_cast<long>(std::floor(lo.z())), k1 = static_cast<long>(std::ceil(hi.z()));
    for (long k = k0; k <= k1; ++k)
      for (long j = j0; j <= j1; ++j)
        for (long i = i0; i <= i1; ++i) visit(Vec3(centre + d * Vec3(i, j, k)), d * d * d);
    return 0;
  }
  double max_radius = 0;
  for (const Vec3& v : g.surface->mesh().vertices) max_radius = std::max(max_radius, (v - centre).norm());
  return for_each_shell_candidate(centre, resolution, max_radius, visit);
}

// Impactor lattice points (relative to its centre), in a fixed order.
std::vector<Vec3> impactor_offsets(double radius, double spacing) {
  std::vector<Vec3> out;
  const auto n = static_cast<long>(std::floor(radius / spacing));
  for (long k = -n; k <= n; ++k)
    for (long j = -n; j <= n; ++j)
      for (long i = -n; i <= n; ++i) {
        const Vec3 x = spacing * Vec3(i, j, k);
        if (x.squaredNorm() < radius * radius * (1.0 - 1e-12)) out.push_back(x);
      }
  if (out.empty()) out.push_back(Vec3::Zero());
  return out;
}

}  // namespace

std::vector<Candidate> shell_candidates(const Vec3& centre, const ResolutionConfig& resolution, double max_radius_m,
                                        int* shells) {
  std::vector<Candidate> out;
  const int n = for_each_shell_candidate(centre, resolution, max_radius_m,
                                         [&](const Vec3& x, double cell) { out.push_back({x, cell}); });
  if (shells) *shells = n;
  return out;
}

ParticleStore build_initial_particles(const ImpactSetup& setup, const TargetMaterialState& target,
                                      double nodes_per_h, int rank, int n_ranks, SetupSummary* summary_out) {
  const auto start = std::chrono::steady_clock::now();
  const ImpactGeometry& g = setup.geometry;
  const MeshQuery& surface = *g.surface;
  const double rho_bulk = target.bulk_density();
  SetupSummary summary;
  summary.min_spacing_m = 1e300;

  // Pass 1: count the kept candidates and their mass (every rank, the same numbers).
  summary.shells = for_each_target_candidate(setup, [&](const Vec3& x, double cell) {
    ++summary.target_candidates;
    if (!surface.inside(x)) return;
    ++summary.target_particles;
    summary.raw_target_mass_kg += rho_bulk * cell;
    const double spacing = std::cbrt(cell);
    summary.min_spacing_m = std::min(summary.min_spacing_m, spacing);
    summary.max_spacing_m = std::max(summary.max_spacing_m, spacing);
  });
  if (summary.target_particles == 0) {
    throw std::invalid_argument("impact set-up: no target particle inside the shape (spacing " +
                                std::to_string(setup.problem.resolution.spacing_at_impact_m) + " m for a body of " +
                                std::to_string(g.properties.volume) + " m^3)");
  }
  summary.expected_target_mass_kg = g.properties.volume * rho_bulk;
  const double mass_factor = setup.problem.resolution.normalise_target_mass && summary.raw_target_mass_kg > 0
                                 ? summary.expected_target_mass_kg / summary.raw_target_mass_kg
                                 : 1.0;
  summary.target_mass_kg = summary.raw_target_mass_kg * mass_factor;

  const ImpactorConfig& impactor = setup.impactor;
  const double radius = g.impactor_radius_m;
  summary.impactor_lattice_spacing_m = radius / impactor.particles_per_radius;
  const std::vector<Vec3> offsets = impactor_offsets(radius, summary.impactor_lattice_spacing_m);
  summary.impactor_particles = offsets.size();
  summary.impactor_mass_kg = impactor.mass_kg;
  summary.impactor_particles_per_radius = impactor.particles_per_radius;
  summary.target_particles_per_impactor_radius = radius / setup.problem.resolution.spacing_at_impact_m;
  if (summary.target_particles_per_impactor_radius < 3.0) {
    summary.notes.push_back("under-resolved impactor accepted (allow_under_resolved): " +
                            std::to_string(summary.target_particles_per_impactor_radius) +
                            " target spacings per impactor radius");
  }
  summary.target_to_impactor_particle_mass =
      rho_bulk * std::pow(summary.min_spacing_m, 3) * mass_factor / (impactor.mass_kg / static_cast<double>(offsets.size()));
  if (summary.target_to_impactor_particle_mass > kMaxSafeParticleMassRatio) {
    summary.notes.push_back("the finest target particles are " + std::to_string(summary.target_to_impactor_particle_mass) +
                            " times heavier than the impactor's (above ~" + std::to_string(static_cast<int>(kMaxSafeParticleMassRatio)) +
                            " a strong target's run can blow up: docs/impact.md, 'Resolution ladder')");
  }
  if (impactor.particles_per_radius < 3.0) {
    summary.notes.push_back("impactor lattice at " + std::to_string(impactor.particles_per_radius) +
                            " particles per radius (" + std::to_string(offsets.size()) + " particles)");
  }

  // This rank's contiguous slice of global ids [0, N): target first, then impactor.
  const std::size_t total = summary.target_particles + summary.impactor_particles;
  const std::size_t lo = total * static_cast<std::size_t>(rank) / static_cast<std::size_t>(n_ranks);
  const std::size_t hi = total * static_cast<std::size_t>(rank + 1) / static_cast<std::size_t>(n_ranks);
  ParticleStore store;
  store.resize_owned(hi - lo);
  auto& position = store.get<field::Position>();
  auto& velocity = store.get<field::Velocity>();
  auto& velocity_half = store.get<field::VelocityHalf>();
  auto& mass = store.get<field::Mass>();
  auto& h = store.get<field::SmoothingLength>();
  auto& density = store.get<field::Density>();
  auto& density_half = store.get<field::DensityHalf>();
  auto& energy = store.get<field::SpecificEnergy>();
  auto& energy_half = store.get<field::SpecificEnergyHalf>();
  auto& material = store.get<field::MaterialId>();
  auto& id = store.get<field::GlobalId>();
  auto& damage = store.get<field::Damage>();
  auto& distension = store.get<field::Distension>();
  auto put = [&](std::size_t global, const Vec3& x, const Vec3& v, double m, double spacing, double rho, double u,
                 int material_id, double alpha) {
    const std::size_t i = global - lo;
    position[i] = x;
    velocity[i] = velocity_half[i] = v;
    mass[i] = m;
    h[i] = nodes_per_h * spacing;
    density[i] = density_half[i] = rho;
    energy[i] = energy_half[i] = u;
    material[i] = material_id;
    id[i] = static_cast<std::int64_t>(global);
    damage[i] = 0.0;
    distension[i] = alpha;
  };

  // Pass 2: materialise this rank's slice.
  const double alpha0 = 1.0 / (1.0 - target.porosity);
  std::size_t kept = 0;
  if (lo < summary.target_particles) {
    for_each_target_candidate(setup, [&](const Vec3& x, double cell) {
      if (kept >= hi || !surface.inside(x)) return;
      if (kept >= lo) {
        put(kept, x, Vec3::Zero(), rho_bulk * cell * mass_factor, std::cbrt(cell), rho_bulk,
            target.specific_energy_J_kg, setup.problem.target_material_id, alpha0);
      }
      ++kept;
    });
  }
  const double impactor_cell = 4.0 / 3.0 * std::numbers::pi * radius * radius * radius / static_cast<double>(offsets.size());
  for (std::size_t k = 0; k < offsets.size(); ++k) {
    const std::size_t global = summary.target_particles + k;
    if (global < lo || global >= hi) continue;
    put(global, g.impactor_centre + offsets[k], g.impactor_velocity, impactor.mass_kg / static_cast<double>(offsets.size()),
        std::cbrt(impactor_cell), impactor.density_kg_m3, impactor.specific_energy_J_kg, impactor.material_id, 1.0);
  }
  summary.build_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (summary_out) *summary_out = summary;
  return store;
}

nlohmann::json to_json(const SetupSummary& s) {
  return {{"target_particles", s.target_particles},
          {"impactor_particles", s.impactor_particles},
          {"target_candidates", s.target_candidates},
          {"shells", s.shells},
          {"min_spacing_m", s.min_spacing_m},
          {"max_spacing_m", s.max_spacing_m},
          {"target_mass_kg", s.target_mass_kg},
          {"raw_target_mass_kg", s.raw_target_mass_kg},
          {"expected_target_mass_kg", s.expected_target_mass_kg},
          {"raw_mass_ratio", s.raw_mass_ratio()},
          {"impactor_mass_kg", s.impactor_mass_kg},
          {"impactor_lattice_spacing_m", s.impactor_lattice_spacing_m},
          {"impactor_particles_per_radius", s.impactor_particles_per_radius},
          {"target_particles_per_impactor_radius", s.target_particles_per_impactor_radius},
          {"target_to_impactor_particle_mass", s.target_to_impactor_particle_mass},
          {"build_seconds", s.build_seconds},
          {"notes", s.notes}};
}

}  // namespace deflect::solver::impact
