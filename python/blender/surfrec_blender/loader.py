"""Finding and importing the surfrec Python module inside Blender.

Blender runs the system Python but starts it without the user's site-packages, so the module
installed by scripts/install-python.sh is not on sys.path there. The candidates, in order: the
folder set in the add-on preferences, the folders of $SURFREC_PYTHONPATH, a plain import, and
the user site-packages of the system Python (where scripts/install-python.sh puts it).
"""
import importlib
import os
import site
import sys

_module = None
_error = ""


def _package_parent(folder):
    """The folder to put on sys.path for `folder`: itself, or its parent if it is the package."""
    folder = os.path.abspath(os.path.expanduser(folder))
    if os.path.basename(folder) == "surfrec" and os.path.isfile(os.path.join(folder, "__init__.py")):
        return os.path.dirname(folder)
    return folder


def _candidates(preference_folder):
    folders = []
    if preference_folder:
        folders.append(_package_parent(preference_folder))
    for entry in os.environ.get("SURFREC_PYTHONPATH", "").split(os.pathsep):
        if entry:
            folders.append(_package_parent(entry))
    folders.append(None)  # a plain import from sys.path as it is
    folders.append(site.getusersitepackages())
    return folders


def _try_import(folder):
    """Imports surfrec with `folder` first on sys.path (None: sys.path unchanged)."""
    if folder is not None:
        if not os.path.isfile(os.path.join(folder, "surfrec", "__init__.py")):
            raise ImportError("no surfrec package in " + folder)
        if folder in sys.path:
            sys.path.remove(folder)
        sys.path.insert(0, folder)
    for name in [n for n in sys.modules if n == "surfrec" or n.startswith("surfrec.")]:
        del sys.modules[name]
    importlib.invalidate_caches()
    return importlib.import_module("surfrec")


def load(preference_folder=""):
    """Imports surfrec from the first candidate that works; returns the module or None."""
    global _module, _error
    reasons = []
    for folder in _candidates(preference_folder):
        try:
            _module = _try_import(folder)
            _error = ""
            return _module
        except Exception as error:  # an ImportError, or a module built for another Python
            reasons.append("%s: %s" % (folder or "sys.path", error))
    _module = None
    _error = ("the surfrec Python module was not found (set its folder in the add-on preferences "
              "or SURFREC_PYTHONPATH); tried " + "; ".join(reasons))
    return None


def module():
    """The imported surfrec module, or None."""
    return _module


def error():
    """Why the module could not be imported ("" when it was)."""
    return _error
