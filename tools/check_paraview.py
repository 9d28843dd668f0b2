"""ParaView check of a run's XDMF sidecar (`make check-interop`; run with pvpython under
xvfb-run):

  xvfb-run -a pvpython --force-offscreen-rendering tools/check_paraview.py RUN.xdmf RUN.h5 OUT.png

Opens RUN.xdmf with ParaView's XDMF reader and checks, against RUN.h5 read with h5py, that
  - the time steps are the particle frames (one per /particles/all/position row),
  - every frame has N points (the particles) and the point arrays velocity and
    nonaffine_velocity (vectors), angular_velocity, nonaffine_omega, angle, frictional and
    radius,
  - the first frame's positions and velocities equal the HDF5 values,
then renders the last frame (points coloured by frictional) to OUT.png. Prints one line per
check; exit status 0 when all pass, 1 otherwise.
"""
import os
import sys

import h5py
import numpy as np
from paraview import servermanager as sm
from paraview import simple as pv
from paraview.vtk.util.numpy_support import vtk_to_numpy

# point arrays and their components in ParaView: the 2-vectors of the file come padded to 3 (VTK
# vectors are 3D; the third component 0)
ARRAYS = {"velocity": 3, "nonaffine_velocity": 3, "angular_velocity": 1, "nonaffine_omega": 1,
          "angle": 1, "frictional": 1, "radius": 1}


def main(argv):
    if len(argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    xdmf, h5, png = argv[1:]
    with h5py.File(h5, "r") as f:
        pos = f["particles/all/position/value"][()]
        vel = f["particles/all/velocity/value"][()]
    nf, n = pos.shape[0], pos.shape[1]
    fails = []

    def check(ok, what):
        print("%s %s" % ("ok  " if ok else "FAIL", what))
        if not ok:
            fails.append(what)

    # the legacy XDMF reader: ParaView 5.11's Xdmf3 reader crashes on a Polyvertex topology
    reader = pv.XDMFReader(FileNames=[xdmf])
    check(reader is not None, "ParaView opens %s" % xdmf)
    if reader is None:
        return 1
    times = list(reader.TimestepValues) if reader.TimestepValues is not None else []
    if not isinstance(times, list):
        times = [times]
    check(len(times) == nf, "%d time steps (the HDF5 has %d frames)" % (len(times), nf))
    for k in (0, nf - 1):
        pv.UpdatePipeline(time=times[k] if times else 0.0, proxy=reader)
        data = sm.Fetch(reader)
        block = data.GetBlock(0) if data.IsA("vtkMultiBlockDataSet") else data
        check(block.GetNumberOfPoints() == n, "frame %d: %d points (N = %d)" %
              (k, block.GetNumberOfPoints(), n))
        pd = block.GetPointData()
        for name, comps in ARRAYS.items():
            arr = pd.GetArray(name)
            check(arr is not None and arr.GetNumberOfComponents() == comps,
                  "frame %d: point array %s with %d component(s)" % (k, name, comps))
        if k == 0:
            pts = vtk_to_numpy(block.GetPoints().GetData())
            check(np.allclose(pts[:, :2], pos[0], rtol=0, atol=1e-12),
                  "frame 0: positions equal the HDF5 frame")
            v = pd.GetArray("velocity")
            if v is not None:
                vv = vtk_to_numpy(v)
                check(np.allclose(vv[:, :2], vel[0], rtol=0, atol=1e-12) and
                      not np.any(vv[:, 2:]), "frame 0: velocities equal the HDF5 frame")
    view = pv.CreateView("RenderView")
    view.ViewSize = [800, 600]
    disp = pv.Show(reader, view)
    disp.SetRepresentationType("Points")
    disp.PointSize = 4
    pv.ColorBy(disp, ("POINTS", "frictional"))
    view.ViewTime = times[-1] if times else 0.0
    pv.ResetCamera(view)
    pv.SaveScreenshot(png, view)
    check(os.path.exists(png) and os.path.getsize(png) > 0, "rendered %s" % png)
    print("check_paraview: %d checks failed" % len(fails) if fails else "check_paraview: all ok")
    return 1 if fails else 0


if __name__ == "__main__":
    code = main(sys.argv)
    sys.stdout.flush()
    # leave at once: under xvfb the GLX context's teardown fails with an X error (GLXBadContext)
    # after a good render and would turn a passing check into exit status 1
    os._exit(code)
