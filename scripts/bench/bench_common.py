"""Helpers shared by the benchmark scripts (e2e.py, vs_splashsurf.py)."""
import os
import threading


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
