// Slices through the impact point along the impactor's path, drawn as SVG from the HDF5 snapshots.
// Particles are squares of their own size (edge (m/ρ)^(1/3), the spacing they occupy), grouped by
// colour level into one <path> each, so a picture costs ~16 bytes per drawn particle.
#include "deflect/campaign/slice.hpp"

#include "deflect/solver/config.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace deflect::campaign {

namespace {

namespace fs = std::filesystem;
using Vec = std::array<double, 3>;

double dot(const Vec& a, const Vec& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec sub(const Vec& a, const Vec& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec scaled(const Vec& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
Vec cross(const Vec& a, const Vec& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double norm(const Vec& a) { return std::sqrt(dot(a, a)); }

std::string number(double x, int digits = 4) {
  char text[40];
  std::snprintf(text, sizeof text, "%.*g", digits, x);
  return text;
}

// The time Value of an XDMF sidecar, without an XML parser (deflect writes it on one line).
bool xdmf_time(const fs::path& xdmf, double& time) {
  std::ifstream in(xdmf);
  std::string line;
  while (std::getline(in, line)) {
    const auto at = line.find("<Time Value=\"");
    if (at == std::string::npos) continue;
    try {
      time = std::stod(line.substr(at + 13));
      return std::isfinite(time);
    } catch (const std::exception&) {
      return false;
    }
  }
  return false;
}

SlicePlane plane_from(const Vec& origin, const Vec& velocity, const std::string& source) {
  const double speed = norm(velocity);
  if (!(speed > 0.0) || !std::isfinite(speed)) throw std::runtime_error(source + ": the impactor's velocity is zero or not finite");
  SlicePlane plane;
  plane.origin = origin;
  plane.along = scaled(velocity, 1.0 / speed);
  // The coordinate axis least aligned with the path (x first on ties), minus its part along the path.
  int axis = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(plane.along[static_cast<std::size_t>(k)]) < std::abs(plane.along[static_cast<std::size_t>(axis)]) - 1e-12) axis = k;
  Vec e{0, 0, 0};
  e[static_cast<std::size_t>(axis)] = 1.0;
  const Vec across = sub(e, scaled(plane.along, dot(e, plane.along)));
  plane.across = scaled(across, 1.0 / norm(across));
  plane.normal = cross(plane.along, plane.across);
  plane.source = source;
  return plane;
}

Vec position_of(const std::vector<double>& x, std::size_t i) { return {x[3 * i], x[3 * i + 1], x[3 * i + 2]}; }

// At most max_bytes of UTF-8 text, cut before a character, not inside one.
std::string clipped(const std::string& text, std::size_t max_bytes) {
  if (text.size() <= max_bytes) return text;
  std::size_t end = max_bytes;
  while (end > 0 && (static_cast<unsigned char>(text[end]) & 0xC0) == 0x80) --end;
  return text.substr(0, end) + "…";
}

// Colour maps as anchors interpolated linearly in sRGB (matplotlib's magma and viridis, 9 anchors).
using Rgb = std::array<int, 3>;
const std::vector<Rgb> magma{{0, 0, 4},      {28, 16, 68},   {79, 18, 123},  {129, 37, 129}, {181, 54, 122},
                             {229, 80, 100}, {251, 135, 97}, {254, 194, 135}, {252, 253, 191}};
const std::vector<Rgb> viridis{{68, 1, 84},    {71, 44, 122},  {59, 81, 139},  {44, 113, 142}, {33, 144, 141},
                               {39, 173, 129}, {92, 200, 99},  {170, 220, 50}, {253, 231, 37}};
const std::vector<Rgb> ejecta_colours{{189, 189, 189}, {230, 85, 13}};  // body grey, ejecta orange

std::string hex(const Rgb& c) {
  char text[8];
  std::snprintf(text, sizeof text, "#%02x%02x%02x", c[0], c[1], c[2]);
  return text;
}
Rgb colour_at(const std::vector<Rgb>& map, double t) {
  t = std::clamp(t, 0.0, 1.0) * static_cast<double>(map.size() - 1);
  const auto k = std::min(static_cast<std::size_t>(t), map.size() - 2);
  const double f = t - static_cast<double>(k);
  Rgb c{};
  for (std::size_t j = 0; j < 3; ++j) c[j] = static_cast<int>(std::lround(map[k][j] + (map[k + 1][j] - map[k][j]) * f));
  return c;
}

// The field's values per particle, its label, unit, colour map and range.
struct FieldValues {
  std::vector<double> values;
  std::string label, unit;
  const std::vector<Rgb>* map = &viridis;
  bool log = false, categorical = false;
  double lo = 0.0, hi = 1.0;
  bool fixed_range = false;
};

std::string available_fields(const solver::output::SnapshotData& s) {
  std::string out;
  for (const auto& name : named_slice_fields()) out += (out.empty() ? "" : ", ") + name;
  const auto& named = named_slice_fields();
  for (std::size_t f = 0; f < s.field_names.size(); ++f)
    if (s.components[f] == 1 && std::find(named.begin(), named.end(), s.field_names[f]) == named.end())
      out += ", " + s.field_names[f];
  return out;
}

FieldValues field_values(const solver::output::SnapshotData& s, const std::string& field) {
  FieldValues out;
  const auto has = [&](const std::string& name) {
    return std::find(s.field_names.begin(), s.field_names.end(), name) != s.field_names.end();
  };
  const auto missing = [&](const std::string& dataset) {
    return std::invalid_argument("the snapshot (t = " + number(s.time) + " s) has no '" + dataset + "' dataset for field '" +
                                 field + "'; fields: " + available_fields(s));
  };
  if (field == "damage") {
    if (!has("damage")) throw missing("damage");
    out.values = s.field("damage");
    out.label = "damage D";
    out.unit = "1";
    out.map = &magma;
    out.lo = 0.0;
    out.hi = 1.0;
    out.fixed_range = true;
  } else if (field == "porosity" || field == "distension") {
    if (!has("distension")) throw missing("distension");
    out.values = s.field("distension");
    if (field == "porosity") {
      for (double& a : out.values) a = a > 0.0 ? 1.0 - 1.0 / a : 0.0;
      out.label = "porosity 1 − 1/α";
    } else {
      out.label = "distension α";
    }
    out.unit = "1";
  } else if (field == "speed") {
    if (!has("velocity")) throw missing("velocity");
    const auto& v = s.field("velocity");
    out.values.resize(v.size() / 3);
    for (std::size_t i = 0; i < out.values.size(); ++i)
      out.values[i] = std::sqrt(v[3 * i] * v[3 * i] + v[3 * i + 1] * v[3 * i + 1] + v[3 * i + 2] * v[3 * i + 2]);
    out.label = "speed |v|";
    out.unit = "m/s";
    out.log = true;  // the impactor's km/s and the target's cm/s in one picture
  } else if (field == "ejecta") {
    if (std::find(s.int_field_names.begin(), s.int_field_names.end(), "ejecta") == s.int_field_names.end())
      throw std::invalid_argument("the snapshot (t = " + number(s.time) +
                                  " s) has no 'ejecta' flag (snapshots of impact runs carry it since deflect "
                                  "wrote the flag); fields: " + available_fields(s));
    const auto& flags = s.int_field("ejecta");
    out.values.assign(flags.begin(), flags.end());
    out.label = "ejecta (orange) / body (grey)";
    out.unit = "flag";
    out.map = &ejecta_colours;
    out.categorical = true;
    out.lo = 0.0;
    out.hi = 1.0;
    out.fixed_range = true;
  } else {
    const auto at = std::find(s.field_names.begin(), s.field_names.end(), field);
    if (at == s.field_names.end() || s.components[static_cast<std::size_t>(at - s.field_names.begin())] != 1)
      throw std::invalid_argument("no scalar field '" + field + "' in the snapshot (t = " + number(s.time) +
                                  " s); fields: " + available_fields(s));
    out.values = s.field(field);
    out.label = field;
    out.unit = s.units[static_cast<std::size_t>(at - s.field_names.begin())];
  }
  return out;
}

struct Mark {
  double across = 0, along = 0, half = 0, value = 0;
};

// The slab: particles within their own half spacing of the plane, with their slice coordinates.
std::vector<Mark> slab_marks(const solver::output::SnapshotData& s, const SlicePlane& plane,
                             const std::vector<double>* values) {
  for (const char* needed : {"position", "mass", "density"})
    if (std::find(s.field_names.begin(), s.field_names.end(), needed) == s.field_names.end())
      throw std::invalid_argument(std::string("the snapshot (t = ") + number(s.time) + " s) has no '" + needed +
                                  "' dataset, which a slice needs");
  const auto& x = s.field("position");
  const auto& m = s.field("mass");
  const auto& rho = s.field("density");
  std::vector<Mark> marks;
  std::vector<double> halves;
  for (std::size_t i = 0; i < s.ids.size(); ++i) {
    if (!(rho[i] > 0.0) || !(m[i] > 0.0)) continue;
    const double half = 0.5 * std::cbrt(m[i] / rho[i]);
    const Vec d = sub(position_of(x, i), plane.origin);
    if (!(std::abs(dot(d, plane.normal)) <= half)) continue;
    marks.push_back({dot(d, plane.across), dot(d, plane.along), half, values ? (*values)[i] : 0.0});
    halves.push_back(half);
  }
  // Expanded, rarefied particles would cover the picture; their squares are capped at 2× the median.
  if (!halves.empty()) {
    auto middle = halves.begin() + static_cast<std::ptrdiff_t>(halves.size() / 2);
    std::nth_element(halves.begin(), middle, halves.end());
    for (auto& mark : marks) mark.half = std::min(mark.half, 2.0 * *middle);
  }
  return marks;
}

// More marks than allowed: the means over square cells, the cell grown until few enough are filled.
std::vector<Mark> binned(const std::vector<Mark>& marks, const SliceFrame& f, int max_marks) {
  const double area = (f.across_max - f.across_min) * (f.along_max - f.along_min);
  double cell = std::sqrt(area / std::max(1, max_marks));
  for (;;) {
    std::map<std::pair<long, long>, std::pair<double, int>> cells;
    for (const auto& mark : marks) {
      const auto key = std::make_pair(static_cast<long>(std::floor((mark.across - f.across_min) / cell)),
                                      static_cast<long>(std::floor((mark.along - f.along_min) / cell)));
      auto& c = cells[key];
      c.first += mark.value;
      c.second += 1;
    }
    if (static_cast<int>(cells.size()) <= max_marks) {
      std::vector<Mark> out;
      for (const auto& [key, sum] : cells)
        out.push_back({f.across_min + (static_cast<double>(key.first) + 0.5) * cell,
                       f.along_min + (static_cast<double>(key.second) + 0.5) * cell, 0.5 * cell,
                       sum.first / sum.second});
      return out;
    }
    cell *= 1.2;
  }
}

// A length of 1, 2 or 5 × 10^k m near `target`.
double nice_length(double target) {
  const double magnitude = std::pow(10.0, std::floor(std::log10(target)));
  for (const double m : {5.0, 2.0, 1.0})
    if (m * magnitude <= target) return m * magnitude;
  return magnitude;
}

std::string escape(const std::string& text) {
  std::string out;
  for (const char c : text) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

constexpr int levels = 24;  // colour levels of a continuous field (one <path> each)
// Layout of a picture [px]: title lines on top, colour bar on the right, scale bar below.
constexpr int pad = 8, top = 38, bar_w = 14, bar_gap = 12, right = 64, bottom = 30;

}  // namespace

const std::vector<std::string>& named_slice_fields() {
  static const std::vector<std::string> names{"damage", "porosity", "distension", "speed", "ejecta"};
  return names;
}

std::vector<SnapshotFile> list_snapshots(const std::string& run_dir) {
  std::vector<SnapshotFile> out;
  const fs::path dir = fs::path(run_dir) / "snapshots";
  std::error_code error;
  if (!fs::is_directory(dir, error)) return out;
  for (const auto& entry : fs::directory_iterator(dir, error)) {
    const auto name = entry.path().filename().string();
    if (name.rfind("snap_", 0) != 0 || entry.path().extension() != ".h5") continue;
    double time = 0.0;
    if (!xdmf_time(solver::output::xdmf_path_for(entry.path().string()), time)) continue;  // not (yet) complete
    out.push_back({entry.path().string(), time});
  }
  std::sort(out.begin(), out.end(), [](const SnapshotFile& a, const SnapshotFile& b) {
    return a.time_s != b.time_s ? a.time_s < b.time_s : a.h5_path < b.h5_path;
  });
  return out;
}

SlicePlane slice_plane(const std::string& run_dir) {
  const fs::path result = fs::path(run_dir) / "result.json";
  if (fs::exists(result)) {
    const auto doc = solver::read_json_file(result.string());
    const auto pointer_p = nlohmann::json::json_pointer("/setup/geometry/impact_point_sim_m");
    const auto pointer_v = nlohmann::json::json_pointer("/setup/geometry/impactor_velocity_sim_m_s");
    if (doc.contains(pointer_p) && doc.contains(pointer_v))
      return plane_from(doc.at(pointer_p).get<Vec>(), doc.at(pointer_v).get<Vec>(), result.string());
  }
  const auto snapshots = list_snapshots(run_dir);
  if (snapshots.empty())
    throw std::runtime_error(run_dir + ": no result.json with setup/geometry and no snapshots: nothing tells where the impact is");
  const auto first = solver::output::read_snapshot(snapshots.front().h5_path);
  const auto& x = first.field("position");
  const auto& v = first.field("velocity");
  const auto& m = first.field("mass");
  // Before the impact only the impactor moves.
  Vec centre{0, 0, 0}, momentum{0, 0, 0};
  double mass = 0.0;
  for (std::size_t i = 0; i < first.ids.size(); ++i) {
    const Vec vi{v[3 * i], v[3 * i + 1], v[3 * i + 2]};
    if (!(norm(vi) > 0.0)) continue;
    for (std::size_t k = 0; k < 3; ++k) {
      centre[k] += m[i] * x[3 * i + k];
      momentum[k] += m[i] * vi[k];
    }
    mass += m[i];
  }
  if (!(mass > 0.0)) throw std::runtime_error(snapshots.front().h5_path + ": no moving particle: cannot tell the impactor's path");
  return plane_from(scaled(centre, 1.0 / mass), scaled(momentum, 1.0 / mass), "initial snapshot " + snapshots.front().h5_path);
}

SliceFrame slice_frame(const solver::output::SnapshotData& snapshot, const SlicePlane& plane) {
  const auto marks = slab_marks(snapshot, plane, nullptr);
  if (marks.empty()) throw std::runtime_error("no particle of the snapshot (t = " + number(snapshot.time) + " s) lies in the slice plane");
  SliceFrame f{1e300, -1e300, 1e300, -1e300};
  for (const auto& mark : marks) {
    f.across_min = std::min(f.across_min, mark.across - mark.half);
    f.across_max = std::max(f.across_max, mark.across + mark.half);
    f.along_min = std::min(f.along_min, mark.along - mark.half);
    f.along_max = std::max(f.along_max, mark.along + mark.half);
  }
  const double size = std::max(f.across_max - f.across_min, f.along_max - f.along_min);
  f.across_min -= 0.08 * size;
  f.across_max += 0.08 * size;
  f.along_max += 0.08 * size;
  // Above the surface (along < 0): room for the ejecta curtain of the later snapshots.
  f.along_min = std::min(f.along_min, 0.0) - 0.35 * size;
  return f;
}

std::size_t slice_svg_bound(int max_marks) {
  // Fixed part (prolog, frame, titles of at most 80 bytes, colour bar, scale bar, notes) measured at
  // under 3 KiB; each
  // colour level's <path> opening ~40 B; each mark "M" x " " y "h" s "v" s "h-" s "z" with 4-digit
  // coordinates at most 24 B.
  return 4096 + 40 * (levels + 2) + static_cast<std::size_t>(std::max(0, max_marks)) * 24;
}

SlicePicture render_slice(const solver::output::SnapshotData& snapshot, const SlicePlane& plane,
                          const SliceFrame& frame, const SliceOptions& options) {
  const FieldValues field = field_values(snapshot, options.field);
  auto marks = slab_marks(snapshot, plane, &field.values);
  SlicePicture picture;
  picture.field = options.field;
  picture.label = field.label;
  picture.unit = field.unit;
  picture.time_s = snapshot.time;
  picture.slab_particles = static_cast<int>(marks.size());

  // Keep what the frame shows.
  std::vector<Mark> shown;
  for (const auto& mark : marks) {
    const bool inside = mark.across >= frame.across_min && mark.across <= frame.across_max &&
                        mark.along >= frame.along_min && mark.along <= frame.along_max;
    if (inside) shown.push_back(mark);
    else ++picture.outside;
  }
  if (static_cast<int>(shown.size()) > options.max_marks) {
    shown = binned(shown, frame, options.max_marks);
    picture.binned = true;
  }
  picture.marks = static_cast<int>(shown.size());

  // Colour range: fixed for bounded quantities, else that of the drawn values.
  double lo = field.lo, hi = field.hi;
  if (!field.fixed_range) {
    lo = 1e300;
    hi = -1e300;
    for (const auto& mark : shown) {
      if (!std::isfinite(mark.value) || (field.log && !(mark.value > 0.0))) continue;
      lo = std::min(lo, mark.value);
      hi = std::max(hi, mark.value);
    }
    if (lo > hi) lo = hi = field.log ? 1.0 : 0.0;
    if (field.log) {
      lo = hi * 1e-4;  // four decades below the fastest: the impactor's km/s to the target's cm/s
    } else if (hi - lo <= std::abs(hi) * 1e-12) {
      const double pad_value = std::max(std::abs(hi) * 0.05, 1e-12);
      lo -= pad_value;
      hi += pad_value;
    }
  }
  picture.value_min = lo;
  picture.value_max = hi;
  const auto unit_position = [&](double value) {
    if (field.categorical) return value > 0.5 ? 1.0 : 0.0;
    if (field.log) return (std::log10(std::max(value, lo)) - std::log10(lo)) / (std::log10(hi) - std::log10(lo));
    return (value - lo) / (hi - lo);
  };
  const int level_count = field.categorical ? 2 : levels;
  const auto level_of = [&](double value) {
    if (!std::isfinite(value)) return -1;
    return std::clamp(static_cast<int>(std::floor(unit_position(value) * level_count)), 0, level_count - 1);
  };
  const auto level_colour = [&](int level) {
    return hex(colour_at(*field.map, field.categorical ? level : (level + 0.5) / level_count));
  };

  // Pixels per metre, the longer side of the frame drawn at plot_px.
  const double w_m = frame.across_max - frame.across_min, h_m = frame.along_max - frame.along_min;
  const double scale = options.plot_px / std::max(w_m, h_m);
  const int plot_w = static_cast<int>(std::lround(w_m * scale)), plot_h = static_cast<int>(std::lround(h_m * scale));
  const int width = pad + plot_w + bar_gap + bar_w + right, height = top + plot_h + bottom;
  const auto px = [&](double across) { return pad + (across - frame.across_min) * scale; };
  const auto py = [&](double along) { return top + (along - frame.along_min) * scale; };

  std::ostringstream svg;
  if (options.standalone) svg << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n";
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"slice\" width=\"" << width << "\" height=\"" << height
      << "\" viewBox=\"0 0 " << width << " " << height << "\" font-family=\"sans-serif\" font-size=\"10\""
      << " data-field=\"" << escape(options.field) << "\" data-time=\"" << number(snapshot.time, 6) << "\" data-marks=\""
      << picture.marks << "\" data-slab=\"" << picture.slab_particles << "\">\n";
  svg << "<rect width=\"" << width << "\" height=\"" << height << "\" fill=\"#fff\"/>\n";
  svg << "<text x=\"" << pad << "\" y=\"13\" font-weight=\"600\">" << escape(clipped(options.title.empty() ? field.label : options.title, 80))
      << "</text>\n<text x=\"" << pad << "\" y=\"27\">" << escape(field.label) << ", t = " << number(snapshot.time * 1e3, 4)
      << " ms" << (picture.binned ? " (cell means)" : "") << "</text>\n";
  svg << "<rect x=\"" << pad << "\" y=\"" << top << "\" width=\"" << plot_w << "\" height=\"" << plot_h
      << "\" fill=\"#f7f7f7\" stroke=\"#999\"/>\n";

  // One path per colour level; the squares are integers of SVG px (the page shows them at 1:1).
  std::vector<std::string> paths(static_cast<std::size_t>(level_count));
  for (const auto& mark : shown) {
    const int level = level_of(mark.value);
    if (level < 0) continue;
    const long side = std::max(1L, std::lround(2.0 * mark.half * scale));
    const long x0 = std::lround(px(mark.across) - 0.5 * static_cast<double>(side));
    const long y0 = std::lround(py(mark.along) - 0.5 * static_cast<double>(side));
    auto& d = paths[static_cast<std::size_t>(level)];
    d += "M" + std::to_string(x0) + " " + std::to_string(y0) + "h" + std::to_string(side) + "v" + std::to_string(side) +
         "h-" + std::to_string(side) + "z";
  }
  svg << "<g class=\"marks\">";
  for (int level = 0; level < level_count; ++level)
    if (!paths[static_cast<std::size_t>(level)].empty())
      svg << "<path fill=\"" << level_colour(level) << "\" d=\"" << paths[static_cast<std::size_t>(level)] << "\"/>";
  svg << "</g>\n";

  // The impact point and the impactor's direction (drawn downwards).
  const double ix = px(0.0), iy = py(0.0);
  svg << "<path d=\"M" << number(ix - 5) << " " << number(iy) << "h10M" << number(ix) << " " << number(iy - 5)
      << "v10\" stroke=\"#08f\" stroke-width=\"1.5\"/>\n";
  svg << "<text x=\"" << number(ix + 6) << "\" y=\"" << top + 11 << "\" fill=\"#08f\">impactor ↓</text>\n";

  // Length scale: 1, 2 or 5 × 10^k m, about a quarter of the window.
  const double length = nice_length(0.25 * w_m);
  const double lx = pad + 4, ly = top + plot_h + 16, lw = length * scale;
  svg << "<path d=\"M" << number(lx) << " " << number(ly - 4) << "v4h" << number(lw) << "v-4\" fill=\"none\" stroke=\"#000\"/>"
      << "<text x=\"" << number(lx + lw + 5) << "\" y=\"" << number(ly) << "\">" << number(length, 3) << " m</text>\n";
  svg << "<text x=\"" << pad + plot_w << "\" y=\"" << number(ly) << "\" text-anchor=\"end\" fill=\"#666\">" << picture.slab_particles
      << " in slice" << (picture.outside > 0 ? ", " + std::to_string(picture.outside) + " outside" : std::string()) << "</text>\n";

  // Colour bar, low values at the bottom.
  const int bx = pad + plot_w + bar_gap, by = top, bh = plot_h;
  if (field.categorical) {
    for (int level = 0; level < 2; ++level)
      svg << "<rect x=\"" << bx << "\" y=\"" << by + (1 - level) * 18 << "\" width=\"" << bar_w << "\" height=\"14\" fill=\""
          << level_colour(level) << "\"/><text x=\"" << bx + bar_w + 4 << "\" y=\"" << by + (1 - level) * 18 + 11 << "\">"
          << (level == 1 ? "ejecta" : "body") << "</text>";
  } else {
    for (int level = 0; level < level_count; ++level) {
      const double y1 = by + bh * (1.0 - static_cast<double>(level + 1) / level_count);
      svg << "<rect x=\"" << bx << "\" y=\"" << number(y1) << "\" width=\"" << bar_w << "\" height=\""
          << number(bh / static_cast<double>(level_count) + 0.5) << "\" fill=\"" << level_colour(level) << "\"/>";
    }
    const auto tick = [&](double t, double value) {
      const double y = by + bh * (1.0 - t);
      svg << "<text x=\"" << bx + bar_w + 3 << "\" y=\"" << number(y + 3) << "\">" << number(value, 3) << "</text>";
    };
    tick(0.0, lo);
    tick(1.0, hi);
    tick(0.5, field.log ? std::sqrt(lo * hi) : 0.5 * (lo + hi));
    svg << "<text x=\"" << bx << "\" y=\"" << by + bh + 14 << "\">[" << escape(field.unit) << "]" << (field.log ? " log" : "")
        << "</text>";
  }
  svg << "\n</svg>\n";
  picture.svg = svg.str();
  return picture;
}

}  // namespace deflect::campaign
