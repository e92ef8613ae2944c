"""Fixtures of the Python module's tests: the CLI beside the module, generated frames, particle blocks."""
import os
import shutil
import subprocess

import numpy as np
import pytest


@pytest.fixture(scope="session")
def cli():
    """The surfrec CLI of the same build (ctest sets SURFREC_CLI)."""
    path = os.environ.get("SURFREC_CLI") or shutil.which("surfrec")
    if not path:
        pytest.fail("SURFREC_CLI is not set and no surfrec is on PATH")
    return path


@pytest.fixture(scope="session")
def frames(cli, tmp_path_factory):
    """A folder of three generated splash frames (splash_1..3.bgeo, radius 0.025)."""
    folder = tmp_path_factory.mktemp("frames")
    subprocess.run([cli, "generate", "-o", str(folder), "-n", "3"], check=True, capture_output=True)
    return folder


def block(n_side, r=0.025, jitter=0.1, seed=1):
    """A jittered cubic block of n_side³ particles at spacing 2r, float32, C-contiguous."""
    rng = np.random.default_rng(seed)
    g = np.arange(n_side, dtype=np.float64) * 2 * r
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    x += rng.uniform(-jitter * r, jitter * r, x.shape)
    return np.ascontiguousarray(x, dtype=np.float32)
