"""Opens an mrmps run's ParaView output with a picture worth looking at: the water coloured by
pressure over 0 .. rho0 g H (the hydrostatic pressure at the bottom of the initial water, from
the frames' `pressure_scale_pa` field data, not from the first frame, where every pressure is
0), the walls grey, each particle drawn at its size (Point Gaussian, `radius_m`), a 2D camera.

Written for ParaView 5.11 (Debian 12's package); the run must have been made with `--vtk N`.

    pvpython assets/paraview/mrmps_view.py OUT_DIR [--time T] [--screenshot FILE.png] [--size WxH]
    MRMPS_OUT=OUT_DIR paraview --script=assets/paraview/mrmps_view.py     # the same in the GUI

`--time` picks the frame nearest T seconds (default: the last one); `--screenshot` saves the
view as PNG (add `--force-offscreen-rendering` after `pvpython` where there is no display).
"""

import argparse
import json
import os
import sys

from paraview.simple import (
    ColorBy,
    GetActiveViewOrCreate,
    GetAnimationScene,
    GetColorTransferFunction,
    GetScalarBar,
    PVDReader,
    Render,
    SaveScreenshot,
    Show,
    Threshold,
)

ROLE_FLUID = 0  # Role::code in the frames' `role` array: 0 fluid, 1 wall, 2 ghost, 3/4 moving


def options():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", nargs="?", default=os.environ.get("MRMPS_OUT"), help="the run's output folder (holds particles.pvd)")
    p.add_argument("--time", type=float, help="time of the frame to show, s (default: the last frame)")
    p.add_argument("--screenshot", help="save the view to this PNG file")
    p.add_argument("--size", default="1600x900", help="screenshot size in pixels, WxH")
    args = p.parse_args(sys.argv[1:] if sys.argv[0] else [])
    if not args.out:
        p.error("give the run's output folder (or set MRMPS_OUT)")
    pvd = os.path.join(args.out, "particles.pvd")
    if not os.path.exists(pvd):
        p.error(f"{pvd} does not exist: run mrmps with --vtk N")
    return args, pvd


def by_role(reader, low, high):
    """The particles whose role code is in [low, high]."""
    t = Threshold(Input=reader)
    t.Scalars = ["POINTS", "role"]
    t.LowerThreshold, t.UpperThreshold = low, high
    t.ThresholdMethod = "Between"
    return t


def gaussian(source, view):
    """Each particle as a disc of its own radius."""
    d = Show(source, view)
    d.SetRepresentationType("Point Gaussian")
    d.ShaderPreset = "Plain circle"
    d.ScaleByArray = 1
    d.SetScaleArray = ["POINTS", "radius_m"]
    d.UseScaleFunction = 0  # the array's values as they are, in metres
    d.GaussianRadius = 1.0
    return d


def main():
    args, pvd = options()
    reader = PVDReader(FileName=pvd)
    scene = GetAnimationScene()
    scene.UpdateAnimationUsingDataTimeSteps()
    times = list(reader.TimestepValues) if hasattr(reader.TimestepValues, "__len__") else [reader.TimestepValues]
    t = times[-1] if args.time is None else min(times, key=lambda x: abs(x - args.time))
    scene.AnimationTime = t
    reader.UpdatePipeline(t)
    scale = reader.FieldData["pressure_scale_pa"].GetRange()[1]

    view = GetActiveViewOrCreate("RenderView")
    view.InteractionMode = "2D"
    view.OrientationAxesVisibility = 0
    view.UseColorPaletteForBackground = 0
    view.Background = [1.0, 1.0, 1.0]

    walls = gaussian(by_role(reader, ROLE_FLUID + 1, 4), view)
    ColorBy(walls, None)
    walls.AmbientColor = walls.DiffuseColor = [0.55, 0.55, 0.55]

    water = gaussian(by_role(reader, ROLE_FLUID, ROLE_FLUID), view)
    ColorBy(water, ("POINTS", "pressure"))
    lut = GetColorTransferFunction("pressure")
    lut.ApplyPreset("Viridis (matplotlib)", True)
    lut.AutomaticRescaleRangeMode = "Never"
    lut.RescaleTransferFunction(0.0, scale)
    bar = GetScalarBar(lut, view)
    bar.Title = "pressure of the water, Pa"
    bar.ComponentTitle = ""
    bar.TitleColor = bar.LabelColor = [0.1, 0.1, 0.1]
    bar.RangeLabelFormat = "%.0f"
    bar.LabelFormat = "%.0f"
    bar.WindowLocation = "Lower Center"
    bar.Orientation = "Horizontal"
    bar.ScalarBarLength = 0.4
    bar.TitleFontSize, bar.LabelFontSize = 12, 11
    water.SetScalarBarVisibility(view, True)

    # The whole tank in the picture, with room below it for the colour bar (after a first
    # render: paraview.simple resets the camera at a view's first).
    Render(view)
    w, h = (int(v) for v in args.size.lower().split("x"))
    x0, x1, y0, y1, _, _ = reader.GetDataInformation().GetBounds()
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1) - 0.08 * (y1 - y0)
    view.ViewSize = [w, h]
    view.CameraParallelProjection = 1
    view.CameraFocalPoint = [cx, cy, 0.0]
    view.CameraPosition = [cx, cy, 10.0 * max(x1 - x0, y1 - y0)]
    view.CameraViewUp = [0.0, 1.0, 0.0]
    view.CameraParallelScale = 0.5 * max((y1 - y0) * 1.35, (x1 - x0) * 1.08 * h / w)
    Render(view)
    summary = os.path.join(args.out, "summary.json")
    scene_name = json.load(open(summary)).get("scene", "") if os.path.exists(summary) else ""
    print(f"{scene_name or pvd}: frame at t = {t:.4f} s of {len(times)}, pressure 0 .. {scale:.0f} Pa")
    if args.screenshot:
        SaveScreenshot(args.screenshot, view, ImageResolution=[w, h], TransparentBackground=0)
        print(f"saved {args.screenshot}")


main()
