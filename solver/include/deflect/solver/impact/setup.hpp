#pragma once
// The impact problem's geometry: the shape model placed in the body frame, the impact point and
// the impactor, all rotated into the simulation frame in which the impactor travels along -z
// (as Kumamoto et al. 2022 did), with the orbital direction o rotated alongside for Delta V.
//
// Frames: file frame (the shape file, scaled to metres) -> body frame (x_body = F (s x_file - origin),
// F's rows the body axes: the paper's +X away from the primary, +Y along the orbital velocity) ->
// simulation frame (x_sim = R x_body, R the smallest rotation taking the impactor's direction to -z).
// Impact point, impactor velocity and orbital direction are given in the body frame.
#include "deflect/solver/config.hpp"
#include "deflect/solver/impact/mesh_query.hpp"

#include <nlohmann/json.hpp>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace deflect::solver::impact {

struct ShapeConfig {
  std::string file;                 // as written in the config
  std::string resolved_path;        // the file actually read
  double metres_per_unit = 1000.0;  // "units": "km" | "m"
  double scale_to_volume_m3 = 0.0;  // 0: not used
  double scale_to_long_axis_m = 0.0;  // 0: not used (long axis = extent along the largest principal axis)
  double scale_factor = 1.0;        // explicit factor when neither target is given
};

struct FrameConfig {
  Vec3 x_axis = Vec3::UnitX();  // body axes in file coordinates
  Vec3 y_axis = Vec3::UnitY();
  bool origin_at_centroid = false;  // "origin": "file" | "centroid"
  bool impactor_along_minus_z = true;
};

enum class Layout { shells, lattice };

struct ResolutionConfig {
  double spacing_at_impact_m = 0.0;  // Delta_0 [m]
  double shell_ratio = 1.0;          // spacing growth per shell outward [1]
  double max_spacing_m = 1e300;      // cap on the spacing [m]
  Layout layout = Layout::shells;
  bool normalise_target_mass = false;  // scale target masses so the total is V rho_solid (1 - phi)
};

struct EjectaRule {
  double min_height_m = 1.0;          // above the original surface
  double escape_speed_m_s = 0.05;     // speed away from the target centroid
};

struct CraterConfig {
  double density_fraction = 0.95;   // below this fraction of the initial density: removed
  double fit_radius_m = 0.0;        // region around the impact point (0: 20 Delta_0)
  double cell_size_m = 0.0;         // height-map cell (0: Delta_0)
  double depth_threshold_m = 0.0;   // a cell is in the crater when depressed by more (0: Delta_0 / 2)
  std::vector<double> times_s;      // when the run should measure the crater (besides the end)
};

struct ProblemConfig {
  ShapeConfig shape;
  FrameConfig frame;
  Vec3 impact_point_body = Vec3::Zero();  // [m]
  double impact_point_tolerance_m = 0.0;  // refuse farther from the surface (0: Delta_0 / 2)
  Vec3 orbital_direction_body = Vec3::UnitY();
  double normal_radius_m = 0.0;           // facets averaged for the surface normal (0: 2 Delta_0)
  std::optional<Vec3> normal_body;        // explicit inward normal (overrides the mesh)
  Vec3 recoil_offset = Vec3::Zero();      // epsilon of Rivkin et al. (2021), body frame
  ResolutionConfig resolution;
  EjectaRule ejecta;
  CraterConfig crater;
  double damage_threshold = 0.5;          // a particle with D above it counts as damaged
  int target_material_id = 0;
};

struct ImpactorConfig {
  nlohmann::json material;             // for the material reader (not interpreted here)
  double mass_kg = 0.0;
  double density_kg_m3 = 0.0;
  Vec3 velocity_body_m_s = Vec3::Zero();
  double particles_per_radius = 3.0;   // lattice spacing = radius / this
  bool allow_under_resolved = false;
  double standoff_m = 0.0;             // gap between the sphere and the tangent plane at the impact point
  std::optional<Vec3> centre_body_m;   // explicit start position (checked against the target)
  double specific_energy_J_kg = 0.0;
  int material_id = 1;
  double radius_m() const;             // (3 m / (4 pi rho))^(1/3)
};

/// Everything in the simulation frame, ready for the particle set-up and the diagnostics.
struct ImpactGeometry {
  Eigen::Matrix3d body_to_sim = Eigen::Matrix3d::Identity();
  double scale_factor = 1.0;              // applied to the file's coordinates (after the unit)
  MeshFileInfo file_info;
  MeshProperties properties;              // of the placed mesh, simulation frame
  std::shared_ptr<const MeshQuery> surface;  // the original surface
  Vec3 impact_point = Vec3::Zero();       // [m] on the surface
  double impact_point_offset_m = 0.0;     // distance of the configured point from the surface
  Vec3 inward_normal = Vec3::Zero();      // n of Rivkin et al., into the target
  Vec3 orbital_direction = Vec3::UnitY();
  Vec3 recoil_offset = Vec3::Zero();
  Vec3 impactor_velocity = Vec3::Zero();  // [m/s]
  Vec3 impactor_centre = Vec3::Zero();    // [m]
  double impactor_radius_m = 0.0;
  double incidence_angle_deg = 0.0;       // between -v and the outward normal
};

struct ImpactSetup {
  ProblemConfig problem;
  ImpactorConfig impactor;
  ImpactGeometry geometry;
};

/// Reads the "problem" section (keys in docs/impact.md) and the "impactor" section. The shape file
/// is looked up as written, then relative to each of `search_dirs` in order (the spec's folder,
/// then the repository). Loads, checks, scales and places the mesh and validates the impact:
/// throws ConfigError naming the file and the JSON pointer for a missing or open mesh, an impact
/// point off the surface (with the distance), an impactor that starts inside the target, and fewer
/// than 3 particles per impactor radius (target spacing or impactor lattice) without
/// "allow_under_resolved": true. Keys "type" (the run layer's) is accepted in the problem section.
ImpactSetup impact_setup_from_json(ConfigSection problem, ConfigSection impactor,
                                   const std::vector<std::string>& search_dirs);

/// The same from a mesh already in the body frame (metres; tests and built-in shapes): skips the
/// file, the scaling and the frame change, then places and validates as above. `what` names the
/// configuration in error messages.
ImpactSetup make_impact_setup(TriangleMesh body_mesh, ProblemConfig problem, ImpactorConfig impactor,
                              const std::string& what = "impact set-up");

/// The smallest rotation that maps the unit vector `from` onto `to` (180 degrees about an axis
/// normal to `from` when they are opposite).
Eigen::Matrix3d rotation_between(const Vec3& from, const Vec3& to);

/// The resolved geometry for run.json / result.json (units in key names).
nlohmann::json to_json(const ImpactSetup& setup);

}  // namespace deflect::solver::impact
