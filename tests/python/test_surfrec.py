"""The surfrec Python module: zero-copy arrays, the CLI's meshes, errors, progress, threads, batches."""
import json
import os
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

import surfrec
from conftest import block


# --- zero copy ---------------------------------------------------------------------------------

def test_mesh_arrays_view_the_mesh():
    mesh = surfrec.reconstruct(block(12), particle_radius=0.025)
    assert mesh.triangles.shape[0] > 1000
    for array in (mesh.vertices, mesh.triangles, mesh.normals, mesh.densities):
        assert array.base is mesh
    assert mesh.vertices.dtype == np.float32 and mesh.vertices.shape[1] == 3
    assert mesh.triangles.dtype == np.uint32 and mesh.triangles.max() < len(mesh.vertices)
    vertices = mesh.vertices
    del mesh  # the array keeps the mesh alive
    assert np.isfinite(vertices).all()


def test_inputs_are_used_in_place_when_no_conversion_is_needed():
    x = block(6)
    assert np.shares_memory(surfrec.Particles(x).positions, x)
    x64 = x.astype(np.float64)
    assert not np.shares_memory(surfrec.Particles(x64).positions, x64)
    strided = np.asfortranarray(x)
    assert not np.shares_memory(surfrec.Particles(strided).positions, strided)
    speed = np.arange(len(x), dtype=np.float32)
    ids = np.arange(len(x), dtype=np.int32)
    p = surfrec.Particles(x, {"speed": speed, "id": ids})
    assert np.shares_memory(p.attributes["speed"], speed) and np.shares_memory(p.attributes["id"], ids)


def test_read_particles_views_the_memory_read(frames):
    p = surfrec.read_particles(frames / "splash_1.bgeo")
    assert p.positions.dtype == np.float32 and p.positions.shape == (len(p), 3)
    assert p.positions.flags.c_contiguous and p.positions.base is not None
    assert set(p.attributes) >= {"velocity", "id"}
    assert p.attributes["velocity"].shape == (len(p), 3)
    again = surfrec.Particles(p.positions)
    assert np.shares_memory(again.positions, p.positions)


# --- the same meshes as the CLI ----------------------------------------------------------------

def test_same_file_bytes_as_surfrec_frame(cli, frames, tmp_path):
    config = tmp_path / "config.json"
    config.write_text(json.dumps({"particle_radius": 0.025, "cube_size": 0.75,
                                  "postprocess": [{"type": "taubin", "params": {"iterations": 5}}]}))
    for ext in ("vtk", "ply"):
        by_cli = tmp_path / f"cli.{ext}"
        subprocess.run([cli, "frame", str(config), "-i", str(frames / "splash_2.bgeo"), "-o", str(by_cli), "-q"],
                       check=True)
        mesh = surfrec.reconstruct(surfrec.read_particles(frames / "splash_2.bgeo").positions, config=config)
        by_python = tmp_path / f"python.{ext}"
        mesh.write(by_python)
        assert by_python.read_bytes() == by_cli.read_bytes()


def test_config_hash_and_file_names_are_the_clis(cli, frames, tmp_path):
    cfg = surfrec.Config({"particle_radius": 0.025, "iso_value": 0.55})
    cfg_file = tmp_path / "c.json"
    cfg.save(cfg_file)
    subprocess.run([cli, "frame", str(cfg_file), "-i", str(frames / "splash_1.bgeo"), "-q"],
                   check=True)
    expected = cfg.mesh_path(frames / "splash_1.bgeo")
    assert os.path.exists(expected) and cfg.hash in expected
    os.remove(expected), os.remove(expected[:-4] + ".json")


def test_float64_input_gives_the_float32_mesh():
    x = block(10)
    a = surfrec.reconstruct(x, particle_radius=0.025)
    b = surfrec.reconstruct(x.astype(np.float64), particle_radius=0.025)
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.triangles, b.triangles)


# --- configuration -----------------------------------------------------------------------------

def test_config_set_get_save(tmp_path):
    cfg = surfrec.Config()
    before = cfg.hash
    cfg.set("kernel.type", "poly6")
    assert cfg.get("kernel.type") == "poly6" and cfg.hash != before
    cfg.set("level_set.params.simd", False)  # changes the speed only: same hash
    hash_poly6 = cfg.hash
    cfg.set("level_set.params.simd", True)
    assert cfg.hash == hash_poly6
    cfg.save(tmp_path / "c.json")
    assert surfrec.Config(tmp_path / "c.json").hash == cfg.hash
    with pytest.raises(surfrec.ConfigError, match=r"^/kernel/type: unknown type \"gauss\""):
        cfg.set("kernel.type", "gauss")
    assert cfg.get("kernel.type") == "poly6"  # unchanged after the error


def test_components_describe_every_parameter():
    c = surfrec.components()
    assert {p["key"] for p in c["top_level"]} == {"particle_radius", "smoothing_length", "cube_size", "iso_value",
                                                  "memory_budget_mb"}
    sph = next(ls for ls in c["level_set"] if ls["name"] == "sph")
    simd = next(p for p in sph["params"] if p["key"] == "simd")
    assert simd["affects_output"] is False and simd["kind"] == "boolean"
    assert any(step["name"] == "decimate" for step in c["postprocess"])


# --- errors carry the CLI's messages -----------------------------------------------------------

def test_errors(tmp_path):
    x = block(6)
    with pytest.raises(surfrec.IoError, match=r"nothing\.bgeo: file does not exist"):
        surfrec.read_particles(tmp_path / "nothing.bgeo")
    corrupt = tmp_path / "corrupt.bgeo"
    corrupt.write_bytes(b"BgeoV\x00\x00\x00\x05" + b"\xff" * 40)
    with pytest.raises(surfrec.IoError, match="corrupt.bgeo"):
        surfrec.read_particles(corrupt)
    with pytest.raises(surfrec.ConfigError, match=r"^/iso_value: value 1\.5 is outside \(0\.0, 1\.0\)"):
        surfrec.reconstruct(x, particle_radius=0.025, iso_value=1.5)
    with pytest.raises(surfrec.ConfigError, match=r"^/particle_radius: particle_radius is required"):
        surfrec.reconstruct(x)
    with pytest.raises(surfrec.ConfigError, match=r"^/kernel/params/table_sise: unknown parameter"):
        surfrec.reconstruct(x, particle_radius=0.025, config={"kernel": {"type": "poly6", "params": {"table_sise": 1}}})
    bad_file = tmp_path / "bad.json"
    bad_file.write_text('{"cube_size": -1}')
    with pytest.raises(surfrec.ConfigError, match=r"^/cube_size: .* \(in .*bad\.json\)$"):
        surfrec.Config(bad_file)
    syntax = tmp_path / "syntax.json"
    syntax.write_text('{"cube_size": }')
    with pytest.raises(surfrec.IoError, match=r"syntax\.json \(line 1\): invalid JSON at column 15"):
        surfrec.Config(syntax)
    with pytest.raises(surfrec.InvalidInput, match=r"positions must be an \(N, 3\) array, got shape \(10, 2\)"):
        surfrec.reconstruct(np.zeros((10, 2)), particle_radius=0.025)
    with pytest.raises(surfrec.InvalidInput, match="no particles to reconstruct"):
        surfrec.reconstruct(np.zeros((0, 3), np.float32), particle_radius=0.025)
    with pytest.raises(surfrec.InvalidInput, match=r"attribute \"v\" must have shape \(216,\)"):
        surfrec.reconstruct(x, particle_radius=0.025, attributes={"v": np.zeros(5)})
    with pytest.raises(surfrec.InvalidInput, match="threads must be at least 1"):
        surfrec.reconstruct(x, particle_radius=0.025, threads=0)
    with pytest.raises(surfrec.ConfigError, match="must be None, a dict, a path or a surfrec.Config"):
        surfrec.reconstruct(x, particle_radius=0.025, config=42)
    assert issubclass(surfrec.IoError, surfrec.Error) and issubclass(surfrec.Error, RuntimeError)


# --- progress, cancellation, threads -----------------------------------------------------------

def test_progress_reports_stages_and_false_cancels():
    x = block(60)  # 216k particles: long enough for several polls
    seen = []
    mesh = surfrec.reconstruct(x, particle_radius=0.025, cube_size=0.5, progress=lambda s, f: seen.append((s, f)))
    assert mesh.triangles.shape[0] > 0 and seen[-1] == ("done", 1.0)
    assert all(f == -1 or 0 <= f <= 1 for _, f in seen)
    calls = []

    def stop(stage, fraction):
        calls.append(stage)
        return False

    with pytest.raises(surfrec.Cancelled, match="cancelled"):
        surfrec.reconstruct(x, particle_radius=0.025, cube_size=0.5, progress=stop)
    assert len(calls) == 1

    def fail(stage, fraction):
        raise ValueError("from the callback")

    with pytest.raises(ValueError, match="from the callback"):
        surfrec.reconstruct(x, particle_radius=0.025, cube_size=0.5, progress=fail)


def test_ctrl_c_cancels_and_raises_keyboard_interrupt():
    x = block(70)
    timer = threading.Timer(0.05, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        surfrec.reconstruct(x, particle_radius=0.025, cube_size=0.4)
    timer.join()
    assert len(surfrec.reconstruct(block(6), particle_radius=0.025).triangles) > 0  # usable afterwards


def test_the_gil_is_released_while_computing():
    x = block(50)
    ticks = []
    done = threading.Event()

    def ticker():
        while not done.is_set():
            ticks.append(1)
            done.wait(0.005)

    t = threading.Thread(target=ticker)
    t.start()
    surfrec.reconstruct(x, particle_radius=0.025, cube_size=0.5)
    done.set()
    t.join()
    assert len(ticks) > 3  # the other Python thread ran during the reconstruction


def test_threads_give_the_same_mesh():
    x = block(14)
    one = surfrec.reconstruct(x, particle_radius=0.025, threads=1)
    two = surfrec.reconstruct(x, particle_radius=0.025, threads=2)
    assert np.array_equal(one.vertices, two.vertices) and np.array_equal(one.triangles, two.triangles)


def test_a_forked_child_reconstructs_without_the_parents_worker_threads():
    x = block(10)
    parent = surfrec.reconstruct(x, particle_radius=0.025, threads=2)  # leaves an idle worker thread
    pid = os.fork()
    if pid == 0:  # the child: the worker object was copied, its thread was not
        try:
            child = surfrec.reconstruct(x, particle_radius=0.025, threads=2)
            os._exit(0 if np.array_equal(child.triangles, parent.triangles) else 1)
        except BaseException:
            os._exit(2)
    for _ in range(600):
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        time.sleep(0.05)
    else:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        pytest.fail("the forked child's reconstruction did not finish within 30 s")
    assert os.waitstatus_to_exitcode(status) == 0


# --- many frames, batches, attributes, meshio --------------------------------------------------

def test_many_frames_through_one_reconstructor(frames):
    rec = surfrec.Reconstructor({"cube_size": 0.75}, particle_radius=0.025)
    meshes = [rec.reconstruct(surfrec.read_particles(frames / f"splash_{k}.bgeo")) for k in (1, 2, 3, 1)]
    assert np.array_equal(meshes[0].vertices, meshes[3].vertices)
    assert len(meshes[0].vertices) != len(meshes[1].vertices)
    fresh = surfrec.reconstruct(surfrec.read_particles(frames / "splash_2.bgeo"), particle_radius=0.025,
                                cube_size=0.75)
    assert np.array_equal(fresh.triangles, meshes[1].triangles)
    assert rec.config_hash == rec.config.hash == meshes[0].config_hash


def test_attributes_are_transferred_to_the_mesh():
    x = block(12)
    velocity = np.tile(np.array([[1.0, 2.0, 3.0]], np.float32), (len(x), 1))
    mesh = surfrec.reconstruct(x, particle_radius=0.025, attributes={"velocity": velocity},
                               config={"postprocess": [{"type": "transfer_attributes",
                                                        "params": {"attributes": ["velocity"]}}]})
    v = mesh.attributes["velocity"]
    assert v.shape == (len(mesh.vertices), 3) and v.base is mesh
    assert np.allclose(v, [1.0, 2.0, 3.0], atol=1e-5)


def test_batch_reports_a_bad_frame_and_finishes_the_rest(frames, tmp_path):
    folder = tmp_path / "sim"
    folder.mkdir()
    for k in (1, 2, 3):
        (folder / f"splash_{k}.bgeo").write_bytes((frames / f"splash_{k}.bgeo").read_bytes())
    (folder / "splash_2.bgeo").write_bytes(b"not a bgeo file")
    cfg = {"particle_radius": 0.025}
    results = surfrec.batch(cfg, folder, threads=2)
    assert [r["status"] for r in results] == ["done", "failed", "done"]
    assert "splash_2.bgeo" in results[1]["message"]
    assert os.path.exists(results[0]["output"])
    again = surfrec.batch(cfg, folder, frames="1:3:2")
    assert [r["status"] for r in again] == ["skipped", "skipped"]


def test_meshes_go_to_meshio(tmp_path):
    meshio = pytest.importorskip("meshio")
    mesh = surfrec.reconstruct(block(10), particle_radius=0.025)
    m = meshio.Mesh(mesh.vertices, [("triangle", mesh.triangles)])
    m.write(tmp_path / "m.vtu")
    back = meshio.read(tmp_path / "m.vtu")
    assert np.allclose(back.points, mesh.vertices)
    assert len(back.cells_dict["triangle"]) == len(mesh.triangles)
