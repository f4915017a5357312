# Opens a deflect snapshot the way a user does in ParaView: the .xdmf with ParaView's default reader
# for it (XDMF3), the default representation, one rendered image. Run with pvbatch (under xvfb-run):
#   pvbatch paraview_open.py SNAP.xdmf OUT.png [--expect-empty]
# Checks, against the HDF5 file read with h5py: the point and cell counts, every field's range, and
# that the image shows something besides the background. --expect-empty is the control: an XDMF
# that ParaView cannot build cells from must fail the cell and image checks (exit 0 only if it does).
import os
import re
import sys

import h5py
import numpy as np
from paraview import servermanager
from paraview.simple import GetActiveViewOrCreate, OpenDataFile, Render, SaveScreenshot, Show
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOImage import vtkPNGReader

xdmf, png = sys.argv[1], sys.argv[2]
expect_empty = "--expect-empty" in sys.argv[3:]
failures = []


def check(condition, what):
    print(("ok   " if condition else "FAIL ") + what)
    if not condition:
        failures.append(what)


reader = OpenDataFile(xdmf)
print("reader:", reader.GetXMLName())
check(reader.GetXMLName() in ("XDMFReader", "Xdmf3ReaderS", "Xdmf3ReaderT"), "the default reader is an XDMF reader")
reader.UpdatePipeline()
data = servermanager.Fetch(reader)
if data.IsA("vtkMultiBlockDataSet"):
    data = data.GetBlock(0)

# The HDF5 file the XDMF names (by bare file name, beside it).
h5_name = re.search(r">([^<>:]+):/particles/position<", open(xdmf).read()).group(1)
h5_path = os.path.join(os.path.dirname(xdmf), h5_name)
with h5py.File(h5_path, "r") as f:
    particles = f["particles"]
    n = particles["id"].shape[0]
    expected = {name: particles[name][:] for name in particles if name != "position"}

check(data.GetNumberOfPoints() == n, "points: %d (file: %d)" % (data.GetNumberOfPoints(), n))
cells_ok = data.GetNumberOfCells() == n
if not expect_empty:
    check(cells_ok, "cells: %d (file: %d particles, one vertex cell each)" % (data.GetNumberOfCells(), n))
    point_data = data.GetPointData()
    seen = set()
    for k in range(point_data.GetNumberOfArrays()):
        array = point_data.GetArray(k)
        name = array.GetName()
        seen.add(name)
        values = vtk_to_numpy(array).reshape(n, -1)
        reference = expected[name].reshape(n, -1)
        # ParaView's arrays are in file row order, as is h5py's read: compare range per component.
        same = np.allclose(values.min(axis=0), reference.min(axis=0), rtol=0, atol=0) and np.allclose(
            values.max(axis=0), reference.max(axis=0), rtol=0, atol=0)
        check(same, "range of %s: [%s .. %s]" % (name, values.min(), values.max()))
    check(seen == set(expected), "every dataset is a point array (missing: %s)" % sorted(set(expected) - seen))

view = GetActiveViewOrCreate("RenderView")
view.OrientationAxesVisibility = 0  # the corner axes would count as drawn pixels in an empty view
Show(reader, view)  # the default representation, as File > Open > Apply gives
view.ResetCamera()
Render(view)
SaveScreenshot(png, view, ImageResolution=[400, 300])
image = vtkPNGReader()
image.SetFileName(png)
image.Update()
pixels = vtk_to_numpy(image.GetOutput().GetPointData().GetScalars()).astype(int)[:, :3]
background = pixels[0]  # a corner
drawn = int(np.count_nonzero(np.abs(pixels - background).sum(axis=1) > 30))
print("image: %d of %d pixels differ from the background %s" % (drawn, len(pixels), background.tolist()))
image_ok = drawn >= 50  # 111 particles of demo_tiny draw about 400

if expect_empty:
    check(not cells_ok and not image_ok, "control: no cells and an empty image (cells %d, drawn pixels %d)"
          % (data.GetNumberOfCells(), drawn))
else:
    check(image_ok, "the image shows the particles")
print("PARAVIEW-CHECK %s (%d failures)" % ("OK" if not failures else "FAILED", len(failures)))
sys.stdout.flush()
# Debian's pvbatch 5.11 under Xvfb ends with "X Error: GLXBadContext" (exit 1) while tearing down the
# render window after all work is done; the verdict is this script's, so leave without the teardown.
os._exit(1 if failures else 0)
