"""Compile CasADi Functions into the on-disk cache in a background process.

``start(fns, name, key, flags)`` saves the Functions (``Function.save``) into a job folder of the
cache and starts ``python -m sphere_opt.dynamics.background JOB``, which runs, at a lower CPU
priority (``nice`` 10), the same :func:`~sphere_opt.dynamics.compile.compile_to_library` call a
foreground build makes, so the library is the one a foreground build would cache under ``key``.
The caller goes on at once: a later solve, in this process or a new one, finds the library.

* One job per library: a marker file ``<library>.pending`` (created exclusively) keeps a second
  caller from starting the same compile; the job removes it when it ends, and a marker older than
  :data:`STALE_S` (a job that was killed) no longer counts.
* A job whose compile fails (a compiler error, no memory, a full disk; not a Ctrl-C) leaves a
  marker ``<library>.failed`` holding the reason, and no job starts for that library while it is
  younger than :data:`RETRY_S` (a day): every run would otherwise save the Functions and fail again.
  A foreground ``build: codegen`` still tries, and shows the compiler's error.
* The job is a plain child process: it outlives a parent that exits, and a Ctrl-C at the terminal
  stops it too (it shares the foreground process group). It writes nothing but the library (made
  atomically by ``compile_to_library``, which removes a partial one) and removes its job folder
  (the saved Functions: 73 MB and 0.5 s of the caller's time for ``circle_4p5_power``'s N = 200);
  a job folder left by a killed job is removed by the next start of the same library name once
  it is stale.
* ``SPHERE_OPT_BACKGROUND_COMPILE=0`` turns it off (the test suite does, but for its own test).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import casadi as ca

from .compile import cache_dir, cached_library, compile_to_library

ENV = "SPHERE_OPT_BACKGROUND_COMPILE"
STALE_S = 1800.0  # a marker this old belongs to a job that did not end (killed): it no longer counts
RETRY_S = 86400.0  # a failed compile is not started again in the background for this long


def enabled() -> bool:
    return os.environ.get(ENV, "1") != "0"


MARKER = ".pending"  # the suffix of a job's marker file beside the library it makes


def marker(so: Path) -> Path:
    return so.with_suffix(MARKER)


FAILED = ".failed"  # the suffix of the marker a failed job leaves, holding why


def failure_marker(so: Path) -> Path:
    return so.with_suffix(FAILED)


def failure(so: Path) -> str | None:
    """Why the last background compile of ``so`` failed, when that was less than :data:`RETRY_S`
    ago; else None (an older marker is removed)."""
    m = failure_marker(so)
    try:
        if time.time() - m.stat().st_mtime < RETRY_S:
            return m.read_text() or "unknown"
        m.unlink(missing_ok=True)
    except OSError:
        pass
    return None


def pending(so: Path) -> bool:
    """A background compile of library ``so`` is under way (its marker exists and is fresh)."""
    try:
        return time.time() - marker(so).stat().st_mtime < STALE_S
    except FileNotFoundError:
        return False


def _claim(so: Path) -> bool:
    """Create ``so``'s marker exclusively; False when a live job holds it."""
    m = marker(so)
    if m.exists() and not pending(so):
        m.unlink(missing_ok=True)  # stale: its job was killed
    try:
        fd = os.open(m, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return False
    os.close(fd)
    return True


def _remove_stale_jobs(name: str) -> None:
    """Remove job folders of ``name`` older than :data:`STALE_S` (their process was killed)."""
    for job in cache_dir().glob(f"{name}_job_*"):
        try:
            if time.time() - job.stat().st_mtime > STALE_S:
                shutil.rmtree(job, ignore_errors=True)
        except FileNotFoundError:
            pass


def start(fns: list[ca.Function], name: str, key: bytes, flags: tuple[str, ...]) -> Path | None:
    """Start compiling ``fns`` into the library ``name`` cached under ``key``; returns where it
    will be, or None when it is not started (turned off, no C compiler, already cached, a job
    for it already under way, or one that failed less than :data:`RETRY_S` ago)."""
    try:  # an unwritable cache leaves the foreground run as it was
        so = cached_library(name, key, flags) if enabled() else None
        if so is None or so.exists() or failure(so) is not None or not _claim(so):
            return None
        _remove_stale_jobs(name)
        job = Path(tempfile.mkdtemp(prefix=f"{name}_job_", dir=cache_dir()))
    except OSError:
        return None
    try:
        for i, f in enumerate(fns):
            f.save(str(job / f"{i}.casadi"))
        (job / "job.json").write_text(
            json.dumps({"name": name, "key": key.hex(), "flags": list(flags), "n": len(fns), "library": str(so)})
        )
        subprocess.Popen(
            [sys.executable, "-m", "sphere_opt.dynamics.background", str(job)],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            close_fds=True,
        )
    except BaseException as exc:  # a failed start leaves the foreground run as it was; a Ctrl-C goes on
        shutil.rmtree(job, ignore_errors=True)
        marker(so).unlink(missing_ok=True)
        if not isinstance(exc, Exception):
            raise
        return None
    return so


def run_job(job: Path) -> int:
    """The background process: compile the job's Functions, then remove the job and the marker;
    a failure (not a Ctrl-C) leaves the ``.failed`` marker with its reason."""
    spec = json.loads((job / "job.json").read_text())
    so = Path(spec["library"])
    why = None
    try:
        if hasattr(os, "nice"):
            os.nice(10)
        fns = [ca.Function.load(str(job / f"{i}.casadi")) for i in range(spec["n"])]
        with warnings.catch_warnings(record=True) as said:
            warnings.simplefilter("always")
            out = compile_to_library(fns, tuple(spec["flags"]), spec["name"], bytes.fromhex(spec["key"]))
        if out is None:
            why = "; ".join(str(w.message) for w in said) or "the compile failed"
        return 0 if out is not None else 1
    except KeyboardInterrupt:  # stopped, not failed: the next run may start it again
        return 1
    except Exception as exc:  # noqa: BLE001 - nobody reads this process's output
        why = f"{type(exc).__name__}: {exc}"
        return 1
    finally:
        if why is not None:
            try:
                failure_marker(so).write_text(why[:2000])
            except OSError:
                pass
        shutil.rmtree(job, ignore_errors=True)
        marker(so).unlink(missing_ok=True)


if __name__ == "__main__":
    sys.exit(run_job(Path(sys.argv[1])))
