#!/usr/bin/env python3
"""Renders raw, smoothed and decimated surfaces of one frame side by side (the spec's Figure 7).

With --figure anisotropic: the isotropic (sph) surface raw and smoothed beside the anisotropic
level set's raw surface (docs/images/anisotropic.png).

Reconstructs the frame three times with the surfrec CLI (raw Marching Cubes; Marching Cubes cleanup
and feature-weighted smoothing as in configs/splashsurf_post.json; the same followed by decimation), then renders the three meshes with VTK's Python
modules, lit, in one row, each labelled with its triangle count. Runs under python3 with
python3-vtk9 (installed with libvtk9-dev) or under ParaView's pvpython; headless under Xvfb:

    xvfb-run -a -s "-screen 0 2560x1200x24" /usr/bin/python3 scripts/render_postprocess.py
    xvfb-run -a -s "-screen 0 2560x1200x24" pvpython scripts/render_postprocess.py

Options: --surfrec BIN (default build/cli/surfrec), --input FILE (default damsmall frame 12 in
../shared/data), --config FILE (default configs/damsmall.json), --cube-size C (in particle radii,
default 1.0), --ratio R (decimation target, default 0.25), --workdir DIR, --output PNG
(default docs/images/postprocess.png), --size WxH.
"""
import argparse
import json
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--surfrec", default=os.path.join(ROOT, "build", "cli", "surfrec"))
    p.add_argument("--input", default=os.path.join(ROOT, "..", "shared", "data", "sph", "damsmall", "bgeo",
                                                   "ParticleData_Fluid_12.bgeo"))
    p.add_argument("--config", default=os.path.join(ROOT, "configs", "damsmall.json"))
    p.add_argument("--cube-size", type=float, default=1.0)
    p.add_argument("--ratio", type=float, default=0.25)
    p.add_argument("--workdir", default=os.path.join(ROOT, "build", "render_postprocess"))
    p.add_argument("--output", default=os.path.join(ROOT, "docs", "images", "postprocess.png"))
    p.add_argument("--size", default="2400x900")
    p.add_argument("--figure", choices=["postprocess", "anisotropic"], default="postprocess")
    p.add_argument("--focus", type=float, nargs=3, default=[-0.85, 1.1, 0.0], help="camera focal point")
    p.add_argument("--eye", type=float, nargs=3, default=[1.6, 2.0, 6.8], help="camera position - focal point")
    # pvpython passes its own flags through; ignore what is not ours.
    args, _ = p.parse_known_args()
    return args


def reconstruct(args, name, steps, level_set="sph"):
    """Runs `surfrec frame` with the given postprocess list; returns (mesh path, triangles)."""
    out = os.path.join(args.workdir, name + ".vtk")
    cmd = [args.surfrec, "frame", args.config, "--input", args.input, "--output", out, "--json",
           "--set", "cube_size=%g" % args.cube_size, "--set", "postprocess=" + json.dumps(steps),
           "--set", "level_set=" + json.dumps(level_set)]
    print("render_postprocess:", " ".join("'%s'" % c if " " in c or "{" in c else c for c in cmd))
    result = subprocess.run(cmd, check=True, stdout=subprocess.PIPE, universal_newlines=True)
    metrics = json.loads(result.stdout)
    triangles = metrics.get("triangles") or metrics.get("metrics", {}).get("triangles")
    return out, triangles


def main():
    args = parse_args()
    os.makedirs(args.workdir, exist_ok=True)
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    # configs/splashsurf_post.json without its normals step: Marching Cubes cleanup, then 25 passes
    # of feature-weighted Laplacian smoothing; then surfrec's own decimator.
    with open(os.path.join(ROOT, "configs", "splashsurf_post.json")) as f:
        smooth = [s for s in json.load(f)["postprocess"] if s["type"] != "normals"]
    decimate = {"type": "decimate", "params": {"ratio": args.ratio}}
    if args.figure == "anisotropic":
        if args.output.endswith("postprocess.png"):
            args.output = os.path.join(ROOT, "docs", "images", "anisotropic.png")
        panels = [
            ("isotropic (sph), raw", "iso", [], "sph"),
            ("isotropic, mc_cleanup + weighted smoothing x25", "iso_smoothed", smooth, "sph"),
            ("anisotropic (Yu & Turk), raw", "aniso", [], "anisotropic"),
        ]
    else:
        panels = [
            ("raw Marching Cubes", "raw", [], "sph"),
            ("mc_cleanup + weighted smoothing x25", "smoothed", smooth, "sph"),
            ("cleaned + smoothed, decimated to %g %%" % (100 * args.ratio), "decimated", smooth + [decimate], "sph"),
        ]
    meshes = []
    for title, name, steps, level_set in panels:
        path, triangles = reconstruct(args, name, steps, level_set)
        meshes.append((title, path, triangles))

    # VTK's own Python modules: python3-vtk9 (which libvtk9-dev brings) or ParaView's pvpython.
    # (Debian 12's python3-paraview conflicts with libvtk9-dev, so plain VTK is the default.)
    from vtkmodules.vtkIOLegacy import vtkPolyDataReader
    from vtkmodules.vtkIOImage import vtkPNGWriter
    from vtkmodules.vtkRenderingCore import (vtkActor, vtkLightKit, vtkPolyDataMapper, vtkRenderer,
                                             vtkRenderWindow, vtkTextActor, vtkWindowToImageFilter)
    import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (registers the OpenGL back end)
    import vtkmodules.vtkRenderingFreeType  # noqa: F401  (text)

    width, height = (int(v) for v in re.split("[x,]", args.size))
    window = vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetSize(width, height)
    window.SetMultiSamples(8)
    for k, (title, path, triangles) in enumerate(meshes):
        reader = vtkPolyDataReader()
        reader.SetFileName(path)
        reader.Update()
        mapper = vtkPolyDataMapper()
        mapper.SetInputConnection(reader.GetOutputPort())
        mapper.ScalarVisibilityOff()
        actor = vtkActor()
        actor.SetMapper(mapper)
        prop = actor.GetProperty()
        prop.SetColor(0.55, 0.72, 0.9)
        prop.SetSpecular(0.4)
        prop.SetSpecularPower(40)
        prop.SetInterpolationToGouraud()
        if k == 2 and args.figure == "postprocess":  # show the triangles of the decimated mesh
            prop.EdgeVisibilityOn()
            prop.SetEdgeColor(0.15, 0.2, 0.35)
        renderer = vtkRenderer()
        renderer.SetViewport(k / 3.0, 0.0, (k + 1) / 3.0, 1.0)
        renderer.SetBackground(1, 1, 1)
        renderer.AddActor(actor)
        lights = vtkLightKit()  # key, fill, back and head lights, as ParaView lights a view
        lights.AddLightsToRenderer(renderer)
        label = vtkTextActor()
        label.SetInput("%s\n%s triangles" % (title, format(triangles, ",")))
        text = label.GetTextProperty()
        text.SetFontSize(max(12, height // 28))
        text.SetColor(0.1, 0.1, 0.1)
        text.SetJustificationToCentered()
        text.SetVerticalJustificationToTop()
        label.GetPositionCoordinate().SetCoordinateSystemToNormalizedViewport()
        label.SetPosition(0.5, 0.97)
        renderer.AddActor2D(label)
        # The splash of the dam break, seen from the front, a little from above and the side.
        camera = renderer.GetActiveCamera()
        camera.SetFocalPoint(*args.focus)
        camera.SetPosition(*[f + e for f, e in zip(args.focus, args.eye)])
        camera.SetViewUp(0, 1, 0)
        camera.SetViewAngle(30)
        renderer.ResetCameraClippingRange()
        window.AddRenderer(renderer)
    window.Render()
    grab = vtkWindowToImageFilter()
    grab.SetInput(window)
    grab.ReadFrontBufferOff()
    grab.Update()
    writer = vtkPNGWriter()
    writer.SetFileName(args.output)
    writer.SetInputConnection(grab.GetOutputPort())
    writer.Write()
    print("render_postprocess: wrote", args.output)


if __name__ == "__main__":
    sys.exit(main())
