#include "deflect/solver/impact/setup.hpp"

#include <cmath>
#include <filesystem>
#include <numbers>
#include <sstream>

namespace deflect::solver::impact {

namespace {

Vec3 to_vec(const std::vector<double>& v) { return Vec3(v[0], v[1], v[2]); }
nlohmann::json to_array(const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

std::string format(double x) {
  std::ostringstream out;
  out.precision(6);
  out << x;
  return out.str();
}
std::string format(const Vec3& v) { return "[" + format(v.x()) + ", " + format(v.y()) + ", " + format(v.z()) + "]"; }

Vec3 required_vector(ConfigSection& section, const std::string& key) {
  if (!section.has(key)) section.fail(key, "an array of 3 numbers (required)");
  return to_vec(section.vector3(key, {0, 0, 0}));
}

Vec3 nonzero_unit(ConfigSection& section, const std::string& key, const Vec3& v) {
  if (!(v.norm() > 0.0)) section.fail(key, "a non-zero vector");
  return v.normalized();
}

std::string resolve_shape_path(ConfigSection& shape, const std::string& file, const std::vector<std::string>& dirs) {
  namespace fs = std::filesystem;
  std::string looked;
  if (fs::path(file).is_absolute()) {
    if (fs::is_regular_file(file)) return file;
    looked = file;
  } else {
    for (const auto& dir : dirs) {
      const fs::path candidate = fs::path(dir) / file;
      if (fs::is_regular_file(candidate)) return candidate.string();
      looked += (looked.empty() ? "" : ", ") + candidate.string();
    }
    if (dirs.empty() && fs::is_regular_file(file)) return file;
  }
  throw ConfigError(shape.file() + ": " + shape.pointer() + "/file: shape file \"" + file + "\" not found (looked for " +
                    looked + ")");
}

}  // namespace

double ImpactorConfig::radius_m() const { return std::cbrt(3.0 * mass_kg / (4.0 * std::numbers::pi * density_kg_m3)); }

Eigen::Matrix3d rotation_between(const Vec3& from, const Vec3& to) {
  const Vec3 a = from.normalized(), b = to.normalized();
  const double c = a.dot(b);
  if (c < -1.0 + 1e-12) {
    // Opposite: half a turn about any axis normal to a.
    Vec3 axis = a.cross(Vec3::UnitX());
    if (axis.norm() < 1e-6) axis = a.cross(Vec3::UnitY());
    axis.normalize();
    return 2.0 * axis * axis.transpose() - Eigen::Matrix3d::Identity();
  }
  const Vec3 v = a.cross(b);
  Eigen::Matrix3d k;
  k << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return Eigen::Matrix3d::Identity() + k + k * k / (1.0 + c);  // Rodrigues
}

namespace {

ImpactSetup place_impact(TriangleMesh body_mesh, ProblemConfig problem, ImpactorConfig impactor,
                         const std::string& problem_where, const std::string& impactor_where) {
  try {
    require_closed_outward(body_mesh, problem_where + "/shape/file");
  } catch (const MeshError& e) {
    throw ConfigError(e.what());
  }
  ImpactSetup setup;
  ImpactGeometry& g = setup.geometry;
  const double spacing = problem.resolution.spacing_at_impact_m;
  const Vec3 velocity_direction = impactor.velocity_body_m_s.normalized();
  g.body_to_sim = problem.frame.impactor_along_minus_z ? rotation_between(velocity_direction, -Vec3::UnitZ())
                                                        : Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d& R = g.body_to_sim;
  transform_mesh(body_mesh, 1.0, Vec3::Zero(), R);
  g.properties = mesh_properties(body_mesh);
  g.surface = std::make_shared<const MeshQuery>(std::move(body_mesh));
  g.orbital_direction = (R * problem.orbital_direction_body).normalized();
  g.recoil_offset = R * problem.recoil_offset;
  g.impactor_velocity = R * impactor.velocity_body_m_s;

  // The impact point must lie on the surface: snap it there within the tolerance, refuse beyond.
  const Vec3 configured_point = R * problem.impact_point_body;
  const ClosestPoint nearest = g.surface->closest(configured_point);
  const double tolerance = problem.impact_point_tolerance_m > 0 ? problem.impact_point_tolerance_m : 0.5 * spacing;
  g.impact_point_offset_m = nearest.distance;
  if (nearest.distance > tolerance) {
    throw ConfigError(problem_where + "/impact_point_m: the impact point " + format(problem.impact_point_body) +
                      " is " + format(nearest.distance) + " m " +
                      (g.surface->inside(configured_point) ? "inside" : "outside") +
                      " the surface of the shape (nearest surface point " +
                      format(R.transpose() * nearest.point) + " m, body frame); allowed: within " + format(tolerance) +
                      " m (impact_point_tolerance_m)");
  }
  g.impact_point = nearest.point;
  const double normal_radius = problem.normal_radius_m > 0 ? problem.normal_radius_m : 2.0 * spacing;
  g.inward_normal = problem.normal_body ? (R * *problem.normal_body).normalized()
                                        : Vec3(-g.surface->mean_normal(g.impact_point, normal_radius));

  // The impactor sphere: on the approach line through the impact point, clear of the tangent plane.
  const Vec3 v_hat = g.impactor_velocity.normalized();
  const double cos_incidence = v_hat.dot(g.inward_normal);
  g.incidence_angle_deg = std::acos(std::clamp(cos_incidence, -1.0, 1.0)) * 180.0 / std::numbers::pi;
  g.impactor_radius_m = impactor.radius_m();
  const double radius = g.impactor_radius_m;
  if (impactor.centre_body_m) {
    g.impactor_centre = R * *impactor.centre_body_m;
  } else {
    if (cos_incidence < 0.05) {
      throw ConfigError(impactor_where + "/velocity_m_s: the impactor does not move into the surface at the impact "
                        "point (angle to the inward normal " + format(g.incidence_angle_deg) + " deg, at most 87 deg)");
    }
    double along = (radius + impactor.standoff_m) / cos_incidence;
    g.impactor_centre = g.impact_point - v_hat * along;
    // The tangent plane is only an estimate of a rough surface: back off along the approach line
    // until the sphere clears the facets by the stand-off.
    for (int iteration = 0; iteration < 100; ++iteration) {
      const double gap = g.surface->signed_distance(g.impactor_centre) - radius - impactor.standoff_m;
      if (gap >= 0.0) break;
      along += (1e-6 * radius - gap) / cos_incidence;
      g.impactor_centre = g.impact_point - v_hat * along;
    }
  }
  const double centre_distance = g.surface->signed_distance(g.impactor_centre);
  if (centre_distance < radius * (1.0 - 1e-9)) {
    throw ConfigError(impactor_where + ": the impactor starts inside the target: its centre " +
                      format(R.transpose() * g.impactor_centre) + " m (body frame) is " +
                      format(std::abs(centre_distance)) + " m " + (centre_distance < 0 ? "inside" : "outside") +
                      " the surface, less than its radius " + format(radius) + " m");
  }

  // Resolution: at least 3 particles per impactor radius, in the impactor and in the target.
  const double target_per_radius = radius / spacing;
  if (!impactor.allow_under_resolved) {
    if (impactor.particles_per_radius < 3.0) {
      throw ConfigError(impactor_where + "/particles_per_radius: " + format(impactor.particles_per_radius) +
                        " particles per impactor radius is under-resolved (at least 3, or set "
                        "\"allow_under_resolved\": true)");
    }
    if (target_per_radius < 3.0) {
      throw ConfigError(problem_where + "/resolution/spacing_at_impact_m: a spacing of " + format(spacing) +
                        " m gives " + format(target_per_radius) + " target particles per impactor radius (" +
                        format(radius) + " m); at least 3 needs a spacing <= " + format(radius / 3.0) +
                        " m, or set \"allow_under_resolved\": true in /impactor");
    }
  }
  setup.problem = std::move(problem);
  setup.impactor = std::move(impactor);
  return setup;
}

}  // namespace

ImpactSetup make_impact_setup(TriangleMesh body_mesh, ProblemConfig problem, ImpactorConfig impactor,
                              const std::string& what) {
  return place_impact(std::move(body_mesh), std::move(problem), std::move(impactor), what + ": /problem",
                      what + ": /impactor");
}

ImpactSetup impact_setup_from_json(ConfigSection problem, ConfigSection impactor_section,
                                   const std::vector<std::string>& search_dirs) {
  ProblemConfig config;
  problem.choice("type", "impact", {"impact"});
  auto shape = problem.section("shape");
  if (!shape.has("file")) shape.fail("file", "the path of an OBJ or PDS .tab shape file (required)");
  config.shape.file = shape.text("file", "");
  const std::string units = shape.choice("units", "km", {"km", "m"});
  config.shape.metres_per_unit = units == "km" ? 1000.0 : 1.0;
  // Absent means "no scaling" (0 internally); a given 0 is refused rather than read as absent.
  config.shape.scale_to_volume_m3 = shape.number("scale_to_volume_m3", 0.0, 0.0, 1e30, false);
  config.shape.scale_to_long_axis_m = shape.number("scale_to_long_axis_m", 0.0, 0.0, 1e12, false);
  config.shape.scale_factor = shape.number("scale_factor", 1.0, 0.0, 1e12, false);
  const int n_scales = (config.shape.scale_to_volume_m3 > 0) + (config.shape.scale_to_long_axis_m > 0) +
                       (shape.has("scale_factor") ? 1 : 0);
  if (n_scales > 1) {
    shape.fail("scale_to_volume_m3", "at most one of scale_to_volume_m3, scale_to_long_axis_m, scale_factor");
  }
  shape.finish();
  config.shape.resolved_path = resolve_shape_path(shape, config.shape.file, search_dirs);

  auto frame = problem.section("frame");
  config.frame.x_axis = nonzero_unit(frame, "x_axis", to_vec(frame.vector3("x_axis", {1, 0, 0})));
  config.frame.y_axis = nonzero_unit(frame, "y_axis", to_vec(frame.vector3("y_axis", {0, 1, 0})));
  if (std::abs(config.frame.x_axis.dot(config.frame.y_axis)) > 1e-6) {
    frame.fail("y_axis", "an axis perpendicular to x_axis");
  }
  config.frame.origin_at_centroid = frame.choice("origin", "file", {"file", "centroid"}) == "centroid";
  config.frame.impactor_along_minus_z = frame.boolean("impactor_along_minus_z", true);
  frame.finish();

  config.impact_point_body = required_vector(problem, "impact_point_m");
  config.impact_point_tolerance_m = problem.number("impact_point_tolerance_m", 0.0, 0.0, 1e6);
  config.orbital_direction_body =
      nonzero_unit(problem, "orbital_direction", to_vec(problem.vector3("orbital_direction", {0, 1, 0})));
  config.normal_radius_m = problem.number("normal_averaging_radius_m", 0.0, 0.0, 1e6);
  if (problem.has("inward_normal")) {
    config.normal_body = nonzero_unit(problem, "inward_normal", to_vec(problem.vector3("inward_normal", {0, 0, 0})));
  }
  config.recoil_offset = to_vec(problem.vector3("recoil_offset", {0, 0, 0}));

  auto resolution = problem.section("resolution");
  config.resolution.spacing_at_impact_m = resolution.number("spacing_at_impact_m", 1e-6, 1e6, false);
  config.resolution.shell_ratio = resolution.number("shell_ratio", 1.0, 1.0, 3.0);
  config.resolution.max_spacing_m = resolution.number("max_spacing_m", 1e300, config.resolution.spacing_at_impact_m, 1e300);
  config.resolution.layout = resolution.choice("layout", "shells", {"shells", "lattice"}) == "lattice" ? Layout::lattice
                                                                                                      : Layout::shells;
  if (config.resolution.layout == Layout::lattice && config.resolution.shell_ratio != 1.0) {
    resolution.fail("shell_ratio", "1 with \"layout\": \"lattice\" (a lattice has one spacing)");
  }
  config.resolution.normalise_target_mass = resolution.boolean("normalise_target_mass", false);
  resolution.finish();

  auto ejecta = problem.section("ejecta");
  config.ejecta.min_height_m = ejecta.number("min_height_m", 1.0, 0.0, 1e6);
  config.ejecta.escape_speed_m_s = ejecta.number("escape_speed_m_s", 0.05, 0.0, 1e6);
  ejecta.finish();

  auto crater = problem.section("crater");
  config.crater.density_fraction = crater.number("density_fraction", 0.95, 0.0, 1.0, false);
  config.crater.fit_radius_m = crater.number("fit_radius_m", 0.0, 0.0, 1e6);
  config.crater.cell_size_m = crater.number("cell_size_m", 0.0, 0.0, 1e6);
  config.crater.depth_threshold_m = crater.number("depth_threshold_m", 0.0, 0.0, 1e6);
  const auto& times = crater.raw("times_s");
  if (!times.is_null()) {
    if (!times.is_array()) crater.fail("times_s", "an array of times in [0, 1e12] s");
    for (const auto& t : times) {
      if (!t.is_number() || t.get<double>() < 0 || t.get<double>() > 1e12) {
        crater.fail("times_s", "an array of times in [0, 1e12] s");
      }
      config.crater.times_s.push_back(t.get<double>());
    }
  }
  crater.finish();
  config.damage_threshold = problem.number("damage_threshold", 0.5, 0.0, 1.0);
  config.target_material_id = static_cast<int>(problem.integer("target_material_id", 0, 0, 1000));
  problem.finish();

  ImpactorConfig impactor;
  impactor.material = impactor_section.raw("material");
  impactor.mass_kg = impactor_section.number("mass_kg", 0.0, 1e15, false);
  impactor.density_kg_m3 = impactor_section.number("density_kg_m3", 0.0, 1e5, false);
  impactor.velocity_body_m_s = required_vector(impactor_section, "velocity_m_s");
  check_body_speed(impactor_section, "velocity_m_s", impactor.velocity_body_m_s.norm());
  impactor.particles_per_radius = impactor_section.number("particles_per_radius", 3.0, 0.0, 100.0, false);
  impactor.allow_under_resolved = impactor_section.boolean("allow_under_resolved", false);
  impactor.standoff_m = impactor_section.number("standoff_m", 0.0, 0.0, 1e6);
  if (impactor_section.has("centre_m")) impactor.centre_body_m = to_vec(impactor_section.vector3("centre_m", {0, 0, 0}));
  impactor.specific_energy_J_kg = impactor_section.number("specific_energy_J_kg", 0.0, 0.0, 1e12);
  impactor.material_id = static_cast<int>(impactor_section.integer("material_id", 1, 0, 1000));
  impactor_section.finish();
  if (impactor.material_id == config.target_material_id) {
    impactor_section.fail("material_id", "a material id different from the target's");
  }

  // Shape: file units -> metres -> scale -> body frame.
  MeshFileInfo file_info;
  TriangleMesh mesh;
  try {
    mesh = read_mesh(config.shape.resolved_path, config.shape.metres_per_unit, &file_info);
    require_closed_outward(mesh, config.shape.resolved_path);
  } catch (const MeshError& e) {
    throw ConfigError(problem.file() + ": " + problem.pointer() + "/shape/file: " + e.what());
  }
  const MeshProperties file_properties = mesh_properties(mesh);
  double scale = config.shape.scale_factor;
  if (config.shape.scale_to_volume_m3 > 0) scale = std::cbrt(config.shape.scale_to_volume_m3 / file_properties.volume);
  if (config.shape.scale_to_long_axis_m > 0) scale = config.shape.scale_to_long_axis_m / file_properties.long_axis();
  Eigen::Matrix3d body_axes;
  body_axes.row(0) = config.frame.x_axis.transpose();
  body_axes.row(1) = config.frame.y_axis.transpose();
  body_axes.row(2) = config.frame.x_axis.cross(config.frame.y_axis).normalized().transpose();
  const Vec3 shift = config.frame.origin_at_centroid ? Vec3(scale * file_properties.centroid) : Vec3(Vec3::Zero());
  transform_mesh(mesh, scale, shift, body_axes);

  ImpactSetup setup = place_impact(std::move(mesh), std::move(config), std::move(impactor),
                                   problem.file() + ": " + problem.pointer(),
                                   impactor_section.file() + ": " + impactor_section.pointer());
  setup.geometry.scale_factor = scale;
  setup.geometry.file_info = file_info;
  return setup;
}

nlohmann::json to_json(const ImpactSetup& setup) {
  const ImpactGeometry& g = setup.geometry;
  const Eigen::Matrix3d& R = g.body_to_sim;
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) rows.push_back(to_array(R.row(i).transpose()));
  return {
      {"shape_file", setup.problem.shape.resolved_path},
      {"scale_factor", g.scale_factor},
      {"vertices_in_file", g.file_info.vertices_in_file},
      {"unreferenced_vertices", g.file_info.unreferenced_vertices},
      {"triangles", g.surface->mesh().triangles.size()},
      {"volume_m3", g.properties.volume},
      {"area_m2", g.properties.area},
      {"long_axis_m", g.properties.long_axis()},
      {"mean_edge_m", g.properties.mean_edge_length},
      {"body_to_sim_rotation", rows},
      {"centroid_sim_m", to_array(g.properties.centroid)},
      {"impact_point_sim_m", to_array(g.impact_point)},
      {"impact_point_offset_m", g.impact_point_offset_m},
      {"inward_normal_sim", to_array(g.inward_normal)},
      {"orbital_direction_sim", to_array(g.orbital_direction)},
      {"impactor_velocity_sim_m_s", to_array(g.impactor_velocity)},
      {"impactor_centre_sim_m", to_array(g.impactor_centre)},
      {"impactor_radius_m", g.impactor_radius_m},
      {"incidence_angle_deg", g.incidence_angle_deg},
  };
}

}  // namespace deflect::solver::impact
