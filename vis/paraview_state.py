"""ParaView view of a grainstate run: particles as spheres of their radius, coloured by coordination (rattlers
grey), and the force-carrying contact network as tubes whose width and colour follow the normal force
(force chains).

Interactive:  paraview --script=vis/paraview_state.py        (then set RUN below, or GRAINSTATE_RUN=DIR)
Batch (PNG):  GRAINSTATE_RUN=out/A GRAINSTATE_PNG=out/A/view.png pvbatch vis/paraview_state.py
              (without a display: xvfb-run -a pvbatch ..., or pvbatch --force-offscreen-rendering)

Reads RUN/particles.pvd and RUN/contacts.pvd (written by `grainstate run`; arrays: radius, coordination,
rattler, velocity, force on points; normal_force, overlap, force_carrying on contact lines). ParaView is not
installed by tools/provision.sh: on Debian 12 its Python module (`python3-paraview`) conflicts with
`libvtk9-dev`, which the build needs. Use ParaView on a workstation (the .pvd/.vtu/.vtp files are portable),
or install `paraview python3-paraview xvfb` after building (apt removes libvtk9-dev; reinstall it to build
again). Checked with Debian's ParaView 5.11.0 under xvfb-run.
"""
import os
import sys

from paraview.simple import (CellDatatoPointData, ColorBy, ExtractSurface, Glyph, GetActiveViewOrCreate, GetAnimationScene,
                             GetColorTransferFunction, PVDReader, Render, ResetCamera, SaveScreenshot, Show, Threshold,
                             Tube)

RUN = os.environ.get("GRAINSTATE_RUN", "out/default")
PNG = os.environ.get("GRAINSTATE_PNG", "")

for name in ("particles.pvd", "contacts.pvd"):
    if not os.path.exists(os.path.join(RUN, name)):
        sys.exit("paraview_state: %s has no %s (set GRAINSTATE_RUN to a grainstate run folder)" % (RUN, name))

view = GetActiveViewOrCreate("RenderView")
view.ViewSize = [1200, 900]
view.Background = [1, 1, 1]
try:  # ParaView >= 5.10 has palettes; the background is then set explicitly
    view.UseColorPaletteForBackground = 0
except AttributeError:
    pass

# ---- particles: spheres scaled by radius (Glyph uses the diameter of a unit sphere source)
particles = PVDReader(FileName=os.path.join(RUN, "particles.pvd"))
spheres = Glyph(Input=particles, GlyphType="Sphere")
spheres.ScaleArray = ["POINTS", "radius"]
spheres.ScaleFactor = 2.0
spheres.GlyphMode = "All Points"
spheres.GlyphType.ThetaResolution = 16
spheres.GlyphType.PhiResolution = 12
sd = Show(spheres, view)
ColorBy(sd, ("POINTS", "coordination"))
lut = GetColorTransferFunction("coordination")
lut.ApplyPreset("Viridis (matplotlib)", True)
lut.RescaleTransferFunction(0.0, 10.0)
sd.SetScalarBarVisibility(view, True)
sd.Opacity = 0.25  # translucent beads, so the force network inside shows

# ---- force chains: force-carrying contacts as tubes, radius and colour by normal force
contacts = PVDReader(FileName=os.path.join(RUN, "contacts.pvd"))
carrying = Threshold(Input=contacts)
carrying.Scalars = ["CELLS", "force_carrying"]
try:  # ParaView >= 5.10
    carrying.LowerThreshold = 0.5
    carrying.UpperThreshold = 1.5
except AttributeError:
    carrying.ThresholdRange = [0.5, 1.5]
on_points = CellDatatoPointData(Input=carrying)  # Tube varies its radius by point scalars
lines = ExtractSurface(Input=on_points)  # Threshold gives an unstructured grid; Tube wants poly data
tubes = Tube(Input=lines)
tubes.Scalars = ["POINTS", "normal_force"]
tubes.VaryRadius = "By Scalar"
tubes.Radius = 0.02 * 1e-3
tubes.RadiusFactor = 8.0
tubes.NumberofSides = 8
td = Show(tubes, view)
ColorBy(td, ("POINTS", "normal_force"))
flut = GetColorTransferFunction("normal_force")
flut.ApplyPreset("Inferno (matplotlib)", True)
td.SetScalarBarVisibility(view, True)

GetAnimationScene().GoToLast()
view.CameraPosition = [1.0, -1.6, 0.9]  # oblique view of the cell
view.CameraFocalPoint = [0.0, 0.0, 0.0]
view.CameraViewUp = [0.0, 0.0, 1.0]
ResetCamera(view)
Render(view)
if PNG:
    SaveScreenshot(PNG, view, ImageResolution=[1200, 900])
    print("paraview_state: wrote %s" % PNG)
