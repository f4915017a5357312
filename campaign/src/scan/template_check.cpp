// check_template_at_axis_ends: the campaign's template is checked by the solver's reader before the
// campaign exists, at both ends of every axis (with the other axes where the constraints allow).
#include "deflect/campaign/config.hpp"

#include "deflect/solver/config.hpp"
#include "deflect/solver/run_spec.hpp"
#include "deflect/sampling/designs.hpp"

#include <cmath>
#include <optional>
#include <sstream>

namespace deflect::campaign {

namespace {

bool runs_deflect_solve(const CampaignConfig& config) {
  if (config.run_template.contains("problem")) return true;
  return config.launcher.kind != "inprocess" && config.launcher.solver.command.empty();
}

std::string number_text(double x) {
  std::ostringstream out;
  out << x;
  return out.str();
}

// A point of the phase's space (constraints met) with axis `axis` at unit coordinate `end`, or none
// when no run of the phase can have that value (the constraints exclude it).
std::optional<std::vector<double>> corner_point(const PhaseConfig& phase, std::size_t axis, double end) {
  sampling::Rng rng(20261218);
  std::vector<double> unit(phase.space.dimension());
  for (int attempt = 0; attempt < 2000; ++attempt) {
    sampling::draw_unit_point(phase.space, rng, unit);
    unit[axis] = end;
    if (!phase.space.satisfies_unit(unit)) continue;
    const Eigen::VectorXd physical = phase.space.to_physical(unit);
    std::vector<double> values(physical.data(), physical.data() + physical.size());
    const auto& bounds = phase.space.axes()[axis];
    values[axis] = end == 0.0 ? bounds.min : bounds.max;  // exactly the bound, not a round trip through log10
    return values;
  }
  return std::nullopt;
}

}  // namespace

void check_template_at_axis_ends(const CampaignConfig& config) {
  if (!runs_deflect_solve(config)) return;
  // The template as it stands first: an error there is not the axes' fault.
  solver::check_run_spec_without_setup(config.run_template, config.file, config.base_dir);
  for (std::size_t p = 0; p < config.phases.size(); ++p) {
    const auto& phase = config.phases[p];
    const auto& axes = phase.space.axes();
    for (std::size_t a = 0; a < axes.size(); ++a) {
      for (const double end : {0.0, 1.0}) {
        const auto point = corner_point(phase, a, end);
        if (!point) continue;
        try {
          solver::check_run_spec_without_setup(make_run_spec(config, *point), config.file, config.base_dir);
        } catch (const solver::ConfigError& e) {
          std::string others;
          for (std::size_t b = 0; b < axes.size(); ++b)
            if (b != a) others += (others.empty() ? "" : ", ") + axes[b].name + " = " + number_text((*point)[b]);
          throw solver::ConfigError(config.file + ": /campaign/phases/" + std::to_string(p) + "/axes/" + axes[a].name +
                                    "/" + (end == 0.0 ? "min" : "max") + ": the runs with " + axes[a].name + " = " +
                                    number_text((*point)[a]) + " would be refused by the solver (checked with " +
                                    (others.empty() ? "no other axis" : others) + "): " + e.what());
        }
      }
    }
  }
}

}  // namespace deflect::campaign
