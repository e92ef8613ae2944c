"""Type stubs of the surfrec Python module (the implementation is the C++ extension _surfrec)."""
import os
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, os.PathLike]
ConfigLike = Union[None, Dict[str, Any], str, os.PathLike, "Config"]
Progress = Optional[Callable[[str, float], Optional[bool]]]

class Error(RuntimeError):
    """Any surfrec error; the message is the CLI's."""
class IoError(Error):
    """A file cannot be read or written; names the file (and the byte offset)."""
class ConfigError(Error):
    """An invalid configuration; starts with the JSON pointer of the key (e.g. /kernel/type)."""
class InvalidInput(Error):
    """Unusable particles or parameters."""
class Cancelled(Error):
    """The progress callback returned False."""

class Particles:
    """Positions and attributes as numpy arrays viewing surfrec's or the caller's memory."""
    def __init__(self, positions: npt.ArrayLike, attributes: Optional[Dict[str, npt.ArrayLike]] = None) -> None: ...
    @property
    def positions(self) -> npt.NDArray[np.float32]:
        """(N, 3) float32 positions."""
    @property
    def attributes(self) -> Dict[str, np.ndarray]:
        """Attribute name -> (N,) or (N, k) array."""
    def __len__(self) -> int: ...

class Mesh:
    """A triangle mesh whose arrays view its own memory (arr.base is the Mesh)."""
    @property
    def vertices(self) -> npt.NDArray[np.float32]:
        """(V, 3) float32."""
    @property
    def triangles(self) -> npt.NDArray[np.uint32]:
        """(T, 3) uint32, counter-clockwise seen from outside."""
    @property
    def quads(self) -> npt.NDArray[np.uint32]:
        """(Q, 4) uint32, empty unless a quads step made them."""
    @property
    def normals(self) -> npt.NDArray[np.float32]:
        """(V, 3) float32 or (0, 3)."""
    @property
    def attributes(self) -> Dict[str, np.ndarray]:
        """Per-vertex arrays (e.g. velocity)."""
    @property
    def densities(self) -> npt.NDArray[np.float32]:
        """Per-particle densities of the reconstruction."""
    @property
    def stats(self) -> Dict[str, Any]:
        """The metrics of `surfrec frame --json`."""
    @property
    def config_hash(self) -> str: ...
    def write(self, path: PathLike, binary: Optional[bool] = None) -> None:
        """Writes .vtk, .ply, .vtp or .obj (by extension), atomically."""
    def edge_table(self) -> Tuple[npt.NDArray[np.uint32], npt.NDArray[np.uint32]]:
        """(edges (E, 2), loop_edges (3T + 4Q,)): unique edges and the edge of every corner."""

class Config:
    """The CLI's JSON configuration, validated."""
    def __init__(self, source: ConfigLike = None) -> None: ...
    def set(self, path: str, value: Any) -> None:
        """Sets a dotted path (e.g. "kernel.type") and validates."""
    def get(self, path: str) -> Any:
        """The effective value at a dotted path."""
    def to_dict(self) -> Dict[str, Any]:
        """The effective configuration."""
    def save(self, path: PathLike) -> None: ...
    @property
    def hash(self) -> str:
        """The eight hex digits of the CLI's output file names."""
    def mesh_path(self, input: PathLike, output_dir: Optional[PathLike] = None) -> str: ...

class Reconstructor:
    """A configuration built once for many frames."""
    def __init__(self, config: ConfigLike = None, *, particle_radius: Optional[float] = None,
                 smoothing_length: Optional[float] = None, cube_size: Optional[float] = None,
                 iso_value: Optional[float] = None) -> None: ...
    def reconstruct(self, positions: Union[npt.ArrayLike, Particles], *,
                    attributes: Optional[Dict[str, npt.ArrayLike]] = None, threads: Optional[int] = None,
                    progress: Progress = None) -> Mesh: ...
    @property
    def config(self) -> Config: ...
    @property
    def config_hash(self) -> str: ...

def read_particles(path: PathLike) -> Particles:
    """Reads a particle file (.bgeo, .vtk, .vtu, .vtp, .ply, .xyz …)."""
def read_mesh(path: PathLike) -> Mesh:
    """Reads a triangle mesh (.vtk, .ply, .vtp, .obj)."""
def reconstruct(positions: Union[npt.ArrayLike, Particles], *, particle_radius: Optional[float] = None,
                smoothing_length: Optional[float] = None, cube_size: Optional[float] = None,
                iso_value: Optional[float] = None, config: ConfigLike = None,
                attributes: Optional[Dict[str, npt.ArrayLike]] = None, threads: Optional[int] = None,
                progress: Progress = None) -> Mesh:
    """Reconstructs one frame. smoothing_length (default 2.0), cube_size (default 1.0) in multiples
    of particle_radius; iso_value default 0.6; keywords override the config's values."""
def batch(config: ConfigLike, folder: PathLike, *, output_dir: Optional[PathLike] = None,
          frames: Union[None, str, int] = None, pattern: Optional[str] = None, threads: Optional[int] = None,
          force: bool = False, progress: Progress = None) -> List[Dict[str, Any]]:
    """Reconstructs a folder's frames as `surfrec batch` does; one metrics dict per frame."""
def components() -> Dict[str, Any]:
    """Every registered component and parameter."""
def default_config() -> Dict[str, Any]: ...
