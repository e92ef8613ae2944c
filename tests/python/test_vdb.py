"""The .vdb output read back with OpenVDB's Python module (python3-openvdb) and imported by Blender."""
import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import surfrec

try:
    import pyopenvdb
except ImportError:
    if os.environ.get("CI"):
        raise
    pytest.skip("python3-openvdb is not installed (scripts/install-deps.sh)", allow_module_level=True)

RADIUS = 0.025
CUBE = 0.75  # in particle radii
ISO = 0.6
BLENDER_SCRIPT = Path(__file__).resolve().parents[1] / "blender" / "import_vdb.py"


@pytest.fixture(scope="module")
def vdb_frame(cli, frames, tmp_path_factory):
    """Frame 1 of the generated splash written as .vdb by `surfrec frame`, with its config file."""
    folder = tmp_path_factory.mktemp("vdb")
    config = folder / "config.json"
    config.write_text(json.dumps({"particle_radius": RADIUS, "cube_size": CUBE, "iso_value": ISO}))
    out = folder / "splash_1.vdb"
    for path in (out, folder / "splash_1.ply"):
        subprocess.run([cli, "frame", str(config), "--input", str(frames / "splash_1.bgeo"), "--output", str(path),
                        "-q"], check=True, capture_output=True)
    return out, config, frames / "splash_1.bgeo"


def mesh_of(vdb_path):
    """surfrec's mesh of the same frame and configuration."""
    return surfrec.read_mesh(vdb_path.with_suffix(".ply"))


def cubic_spline(r, h):
    """The cubic spline kernel W(r; h), support 2h (docs/architecture.md)."""
    q = r / h
    sigma = 1.0 / (np.pi * h ** 3)
    inner = 1.0 - 1.5 * q ** 2 + 0.75 * q ** 3
    outer = 0.25 * np.clip(2.0 - q, 0.0, None) ** 3
    return sigma * np.where(q < 1.0, inner, outer)


def test_grids_classes_and_transform(vdb_frame):
    path, _, _ = vdb_frame
    grids, meta = pyopenvdb.readAll(str(path))
    by_name = {g.name: g for g in grids}
    assert set(by_name) == {"surface", "phi", "density", "velocity"}  # the splash has velocities
    assert meta["creator"] == "surfrec"
    assert by_name["surface"].gridClass == pyopenvdb.GridClass.LEVEL_SET
    assert by_name["density"].gridClass == pyopenvdb.GridClass.FOG_VOLUME
    assert by_name["velocity"].activeVoxelCount() == by_name["density"].activeVoxelCount()
    for grid in grids:
        assert grid.transform.voxelSize() == pytest.approx((CUBE * RADIUS,) * 3)
        assert grid.transform.indexToWorld((4, -3, 2)) == pytest.approx((4 * CUBE * RADIUS, -3 * CUBE * RADIUS,
                                                                          2 * CUBE * RADIUS))
        if grid.name != "velocity":
            assert grid["surfrec_iso_value"] == pytest.approx(ISO)
        assert grid.activeVoxelCount() > 1000
    assert by_name["phi"].background == pytest.approx(-ISO)
    assert by_name["density"].background == 0.0


def test_phi_matches_the_sph_sum_at_sample_points(vdb_frame):
    """Φ(x) = −c + Σ_j W(x − x_j; h) / ρ_j, summed here over all particles by brute force."""
    path, config, particles_file = vdb_frame
    positions = surfrec.read_particles(particles_file).positions.astype(np.float64)
    densities = surfrec.reconstruct(positions, config=str(config)).densities.astype(np.float64)
    assert densities.shape == (len(positions),)
    phi = pyopenvdb.read(str(path), "phi")
    h = 2.0 * RADIUS
    rng = np.random.default_rng(3)
    values = [(ijk, value) for ijk, value in ((item.min, item.value) for item in phi.citerOnValues())
              if abs(value) < 0.4]  # voxels near the surface, where the sum varies most
    assert len(values) > 100
    compared = 0
    for index in rng.choice(len(values), 60, replace=False):
        ijk, value = values[index]
        x = np.array(phi.transform.indexToWorld(ijk))
        expected = -ISO + np.sum(cubic_spline(np.linalg.norm(positions - x, axis=1), h) / densities)
        assert value == pytest.approx(expected, abs=2e-3), ijk
        compared += 1
    assert compared == 60


def test_surface_distance_is_zero_on_the_mesh(vdb_frame):
    path, _, _ = vdb_frame
    mesh = mesh_of(path)
    surface = pyopenvdb.read(str(path), "surface")
    accessor = surface.getConstAccessor()
    voxel = CUBE * RADIUS
    worst = 0.0
    for v in mesh.vertices[::50]:
        ijk = tuple(int(round(c / voxel)) for c in v)
        worst = max(worst, abs(accessor.getValue(ijk)))
    assert worst < voxel  # the nearest voxel centre is at most half a diagonal (0.87 voxel) from the surface
    inside = accessor.getValue(tuple(int(round(c / voxel)) for c in mesh.vertices.mean(axis=0)))
    assert surface.background == pytest.approx(3 * voxel)
    assert abs(inside) <= surface.background


def test_blender_imports_the_vdb_as_a_volume(vdb_frame):
    blender = shutil.which("blender")
    if not blender:
        if os.environ.get("CI"):
            pytest.fail("blender is not installed (scripts/install-deps.sh --blender)")
        pytest.skip("blender is not installed")
    path, _, _ = vdb_frame
    vertices = mesh_of(path).vertices
    bounds = [*vertices.min(axis=0), *vertices.max(axis=0)]
    # Blender's Volume to Mesh of the `surface` grid at 0 and of `density` at c must have the mesh's
    # bounds within a voxel.
    run = subprocess.run([blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python",
                          str(BLENDER_SCRIPT), "--", str(path), str(ISO), *map(str, bounds), str(CUBE * RADIUS)],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    assert "surfrec vdb import: ok" in run.stdout


def test_velocity_is_the_shepard_interpolation_of_the_particles(vdb_frame):
    """v(x) = Σ_j V_j v_j W / Σ_j V_j W at sample voxels, by brute force."""
    path, config, particles_file = vdb_frame
    particles = surfrec.read_particles(particles_file)
    positions = particles.positions.astype(np.float64)
    velocities = particles.attributes["velocity"].astype(np.float64)
    densities = surfrec.reconstruct(positions, config=str(config)).densities.astype(np.float64)
    grid = pyopenvdb.read(str(path), "velocity")
    items = [(item.min, item.value) for item in grid.citerOnValues()]
    rng = np.random.default_rng(4)
    for index in rng.choice(len(items), 40, replace=False):
        ijk, value = items[index]
        x = np.array(grid.transform.indexToWorld(ijk))
        w = cubic_spline(np.linalg.norm(positions - x, axis=1), 2.0 * RADIUS) / densities
        expected = (w[:, None] * velocities).sum(axis=0) / w.sum()
        assert np.allclose(value, expected, atol=2e-3 * (1 + np.abs(expected).max())), ijk
