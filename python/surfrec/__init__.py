"""surfrec: surface reconstruction of SPH particle fluids, numpy in, numpy out.

    import numpy as np, surfrec
    mesh = surfrec.reconstruct(positions, particle_radius=0.025)   # (N, 3) float32 or float64
    mesh.vertices, mesh.triangles                                  # numpy views of the mesh
    mesh.write("surface.ply")

See docs/python.md for the whole API.
"""

from ._surfrec import (  # noqa: F401
    Cancelled,
    Config,
    ConfigError,
    Error,
    InvalidInput,
    IoError,
    Mesh,
    Particles,
    Reconstructor,
    __version__,
    batch,
    components,
    default_config,
    read_mesh,
    read_particles,
    reconstruct,
)

__all__ = [
    "Cancelled", "Config", "ConfigError", "Error", "InvalidInput", "IoError", "Mesh", "Particles",
    "Reconstructor", "batch", "components", "default_config", "read_mesh", "read_particles", "reconstruct",
]
