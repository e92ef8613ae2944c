"""surfrec: surface reconstruction of SPH particle fluids, numpy in, numpy out.

    import numpy as np, surfrec
    mesh = surfrec.reconstruct(positions, particle_radius=0.025)   # (N, 3) float32 or float64
    mesh.vertices, mesh.triangles                                  # numpy views of the mesh
    mesh.write("surface.ply")

See docs/python.md for the whole API.
"""

import os as _os

# The .vdb writer and OpenMesh's decimator are plugins loaded on first use; an installed package
# carries them beside the module.
for _stem, _variable in (("surfrec_vdb", "SURFREC_VDB_PLUGIN"), ("surfrec_openmesh", "SURFREC_OPENMESH_PLUGIN")):
    for _name in ("lib" + _stem + ".so", _stem + ".dll", "lib" + _stem + ".dylib"):
        _plugin = _os.path.join(_os.path.dirname(__file__), _name)
        if _os.path.isfile(_plugin):
            _os.environ.setdefault(_variable, _plugin)

from ._surfrec import (  # noqa: F401,E402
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
