"""Helpers shared by the benchmark scripts (e2e.py, vs_splashsurf.py, python_vs_pysplashsurf.py, ...)."""
import os
import subprocess
import threading
from pathlib import Path


def kill_on_timeout(process, timeout):
    """Starts a timer that kills `process`'s process group after `timeout` seconds.

    Returns (timer, expired): cancel the timer once the process has been waited for; `expired` is
    set if the timer fired. A blocking wait with this timer, rather than Popen.wait(timeout=...),
    which polls in steps of up to 50 ms, keeps the measured wall time exact.
    """
    expired = threading.Event()

    def kill():
        expired.set()
        os.killpg(process.pid, 9)

    timer = threading.Timer(timeout, kill)
    timer.start()
    return timer, expired


def ensure_generated(path, arguments, shared):
    """Writes `path` (a .vtk file, with its .json description beside it) with
    ../shared/peers/make_particles.py and `arguments` (e.g. ["dam", "--n", "1000000", "--r", "0.025"]),
    unless it exists; under a temporary name until complete."""
    path = Path(path)
    if path.exists():
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".partial")
    subprocess.run(["/usr/bin/python3", str(Path(shared) / "peers" / "make_particles.py")] + list(arguments) +
                   ["--formats", "vtk", "--out", str(tmp)], check=True, stdout=subprocess.DEVNULL)
    Path(str(tmp) + ".json").replace(path.with_suffix(".json"))
    Path(str(tmp) + ".vtk").replace(path)
