"""The particle files of a simulation folder, by frame number.

A pattern has `{}` where the number goes (`ParticleData_Fluid_{}.bgeo`), as `surfrec frames`
and `--pattern` use it. Without one, the most frequent name shape with a trailing number among the
particle files is taken (what `surfrec frames` detects for one sequence).
"""
import os
import re
import time

PARTICLE_EXTENSIONS = (".bgeo", ".vtk", ".vtu", ".vtp", ".ply", ".xyz")
_NUMBERED = re.compile(r"^(.*?)(\d+)(\.[^.]+)$")


def _listing(folder):
    try:
        return os.listdir(folder)
    except OSError as error:
        raise FileNotFoundError("cannot read the simulation folder %s: %s" % (folder, error.strerror))


def detect(folder, pattern=""):
    """{frame number: path} of the sequence in `folder` (with `pattern`, or the detected one)."""
    if not folder:
        raise ValueError("no simulation folder set (scene.surfrec.folder)")
    names = _listing(folder)
    if pattern:
        if "{}" not in pattern:
            raise ValueError("the frame pattern %r has no {} for the frame number" % pattern)
        prefix, suffix = pattern.split("{}", 1)
        exact = re.compile("^" + re.escape(prefix) + r"(\d+)" + re.escape(suffix) + "$")
        found = {int(m.group(1)): n for n in names for m in [exact.match(n)] if m}
    else:
        shapes = {}
        for name in names:
            match = _NUMBERED.match(name)
            if match and match.group(3).lower() in PARTICLE_EXTENSIONS and "_surface_" not in name:
                shapes.setdefault((match.group(1), match.group(3)), {})[int(match.group(2))] = name
        found = max(shapes.values(), key=len) if shapes else {}
    if not found:
        raise FileNotFoundError("no particle frames in %s%s" % (folder, " matching " + pattern if pattern else ""))
    return {number: os.path.join(folder, name) for number, name in sorted(found.items())}


def describe(frames):
    """"20 frames, 1-20" for the panel."""
    numbers = sorted(frames)
    return "%d frames, %d-%d" % (len(numbers), numbers[0], numbers[-1])


def path_of(folder, pattern, number):
    """The particle file of frame `number`, or an error listing what is there."""
    frames = detect(folder, pattern)
    if number not in frames:
        raise FileNotFoundError("frame %d is not in %s (%s)" % (number, folder, describe(frames)))
    return frames[number]


_summaries = {}


def summary(folder, pattern, max_age=2.0):
    """The panel's line about the folder ("20 frames, 1-20" or the error), listed again at most
    every `max_age` seconds (the panel is drawn often; a running simulation adds frames)."""
    now = time.monotonic()
    cached = _summaries.get((folder, pattern))
    if cached and now - cached[0] < max_age:
        return cached[1]
    try:
        text = describe(detect(folder, pattern))
    except Exception as error:
        text = str(error)
    _summaries[(folder, pattern)] = (now, text)
    return text
