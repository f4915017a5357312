#pragma once
// Cross-sections of one run's snapshots (docs/output.md, "Pictures"): the particles within half a
// particle spacing of the plane that holds the impactor's path and the impact point, drawn as SVG,
// coloured by one field, with a colour bar, a length scale and the impact point marked. The page of
// `deflect report` and the file of `deflect show` are made by the same functions.
#include "deflect/solver/output.hpp"

#include <array>
#include <string>
#include <vector>

namespace deflect::campaign {

/// One snapshot of a run folder, as listed from snapshots/ (time read from its XDMF sidecar).
struct SnapshotFile {
  std::string h5_path;
  double time_s = 0.0;
};
/// The complete snapshots of run_dir/snapshots in time order (none: an empty list).
std::vector<SnapshotFile> list_snapshots(const std::string& run_dir);

/// The slice plane in the simulation frame: through `origin` (the impact point), spanned by `along`
/// (the impactor's direction of motion, drawn downwards) and `across`; `normal` = along × across.
struct SlicePlane {
  std::array<double, 3> origin{}, along{}, across{}, normal{};
  std::string source;  // where the geometry came from ("result.json" or "initial snapshot")
};
/// From result.json's setup.geometry (impact point, impactor velocity); for a run without a
/// result.json yet, from its earliest snapshot (the moving particles: the impactor's centre and
/// velocity). `across` is the coordinate axis least aligned with the path, made orthogonal to it.
/// Throws std::runtime_error naming the run folder when neither gives a path.
SlicePlane slice_plane(const std::string& run_dir);

/// The drawn window in slice coordinates [m]: across ∈ [across_min, across_max], along (depth below
/// the impact point, positive into the target) ∈ [along_min, along_max].
struct SliceFrame {
  double across_min = 0, across_max = 0, along_min = 0, along_max = 0;
};
/// The slab's particles of `snapshot` (normally the run's first) with a margin, and room above the
/// surface for the ejecta curtain; one frame for every time of a run keeps its pictures comparable.
SliceFrame slice_frame(const solver::output::SnapshotData& snapshot, const SlicePlane& plane);

/// The fields a slice can show besides any scalar dataset of the snapshot: "damage" (D, 0..1),
/// "porosity" (1 − 1/distension), "distension", "speed" (|velocity|, log colour scale) and "ejecta"
/// (the solver's ejecta flag).
const std::vector<std::string>& named_slice_fields();

struct SliceOptions {
  std::string field = "damage";
  std::string title;            // first line of the picture (e.g. the run's name); may be empty
  int max_marks = 1200;         // more particles in the slab are averaged onto square cells
  int plot_px = 300;            // the longer side of the drawn window, in SVG pixels
  bool standalone = true;       // an SVG file of its own (XML prolog, xmlns) rather than inline HTML
};

struct SlicePicture {
  std::string svg;
  std::string field, label, unit;
  double time_s = 0.0;
  int slab_particles = 0;   // particles of the slab
  int outside = 0;          // slab particles outside the frame (not drawn)
  int marks = 0;            // squares drawn: particles, or cells when binned
  bool binned = false;
  double value_min = 0.0, value_max = 0.0;  // the colour bar's range
};

/// Draws one field of one snapshot. Throws std::invalid_argument naming the field (and the
/// fields that exist) when the snapshot lacks it.
SlicePicture render_slice(const solver::output::SnapshotData& snapshot, const SlicePlane& plane,
                          const SliceFrame& frame, const SliceOptions& options);

/// An upper bound on the bytes of render_slice's SVG for `max_marks` (checked by the tests).
std::size_t slice_svg_bound(int max_marks);

}  // namespace deflect::campaign
