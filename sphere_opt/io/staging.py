"""A folder built over a long run (``compare``'s) in a locked staging folder beside its target,
renamed into place at the end: the target complete or absent, whatever interrupts the run.

The staging folder is ``.<name>.staging`` beside ``out``, held under an exclusive ``flock`` for
the whole run: a second run into the same ``out`` is refused at once (it does not wait: a
comparison takes minutes), and runs into different folders never meet. The kernel releases the
lock when its process ends however it ends, so a folder left by a killed run is taken over and
emptied by the next one. ``finish`` renames the folder into place (onto ``out`` if that is absent
or empty, else ``out-2``, ``out-3``, ... as a result folder is; with ``replace`` an earlier
comparison there is replaced) with signals deferred.
"""

from __future__ import annotations

import fcntl
import os
import shutil
import tempfile
from pathlib import Path

from ..core import interrupts
from ..core.errors import RunRefused


class Staging:
    """The staging folder of ``out`` (see the module docstring); :meth:`open` takes it."""

    def __init__(self, out: Path, replace: bool = False):
        if out.name in ("", ".", ".."):
            raise RunRefused(f"--out {out}: name the folder itself")
        self.out, self.replace = out, replace
        self.path = out.with_name(f".{out.name}.staging")
        self._fd: int | None = None

    def open(self) -> Path:
        """Make and lock the staging folder, empty (RunRefused if another run holds it)."""
        self.out.parent.mkdir(parents=True, exist_ok=True)
        for _ in range(10):
            self.path.mkdir(exist_ok=True)
            try:
                fd = os.open(self.path, os.O_RDONLY | os.O_DIRECTORY)
            except FileNotFoundError:  # renamed into place by the run that held it: make a new one
                continue
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                raise RunRefused(
                    f"--out {self.out}: another compare is writing it (in {self.path}); wait for it"
                ) from None
            try:
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)  # locked the folder just after its run renamed it into place: not ours
        else:
            raise RunRefused(f"--out {self.out}: {self.path} keeps changing (other runs?)")
        self._fd = fd
        for p in self.path.iterdir():  # what a killed run left
            shutil.rmtree(p) if p.is_dir() and not p.is_symlink() else p.unlink()
        return self.path

    def finish(self) -> Path:
        """Rename the staging folder into place; returns the folder it became. With ``replace``, an
        earlier comparison (a folder holding comparison.json) at ``out`` is replaced whole."""
        from .result import _rename_into_place

        with interrupts.phase("defer"):
            try:
                if self.replace and (self.out / "comparison.json").is_file() and not self.out.is_symlink():
                    old = Path(tempfile.mkdtemp(dir=self.out.parent, prefix=f".{self.out.name}.old-"))
                    os.rename(self.out, old / "x")
                    shutil.rmtree(old, ignore_errors=True)
                return _rename_into_place(self.path, self.out, replace=False)
            finally:
                self.close()

    def abandon(self) -> None:
        """Delete the staging folder (nothing of the run is kept)."""
        with interrupts.phase("defer"):
            shutil.rmtree(self.path, ignore_errors=True)
            self.close()

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # releases the lock
            self._fd = None
