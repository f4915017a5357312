#pragma once
// Shared set-up of the solid verification problems (internal to solver/src/verify/).
#include "problem.hpp"

#include <cmath>
#include <functional>
#include <string>

namespace deflect::solver::verify {

/// The config file name errors should name.
inline std::string config_name(const ProblemContext& context, const std::string& problem) {
  return context.options.config_path.empty() ? "<" + problem + " defaults>" : context.options.config_path;
}

/// Fills the cells of an nx x ny x nz cubic lattice of spacing dx starting at `origin` (cell
/// centres), with density rho and the velocity given by `velocity(position)`; ids continue from `id`.
/// `keep(position)` may drop lattice points (e.g. to cut out a ring).
inline void add_lattice(ParticleStore& store, std::int64_t& id, const ProblemContext& context, const Vec3& origin,
                        long nx, long ny, long nz, double dx, double rho, double nodes_per_h, int material,
                        const std::function<Vec3(const Vec3&)>& velocity,
                        const std::function<bool(const Vec3&)>& keep = {}) {
  for (long i = 0; i < nx; ++i)
    for (long j = 0; j < ny; ++j)
      for (long k = 0; k < nz; ++k) {
        const Vec3 x = origin + dx * Vec3(i + 0.5, j + 0.5, k + 0.5);
        if (keep && !keep(x)) continue;
        ParticleSeed seed{x, velocity(x), rho * dx * dx * dx, rho, 0.0, nodes_per_h * dx, material};
        add_owned_share(store, id++, seed, context.rank, context.size);
      }
}

/// Sum over owned particles of value(i), summed over ranks.
inline double global_sum(const Simulation& simulation, const std::function<double(std::size_t)>& value) {
  double local = 0.0;
  for (std::size_t i = 0; i < simulation.particles().n_owned(); ++i) local += value(i);
  return simulation.domain().sum(local);
}

}  // namespace deflect::solver::verify
