"""An output folder belongs to one run at a time.

:func:`claimed` holds an exclusive lock (``fcntl.flock``) on ``<folder>/.lock`` for the whole
run, with the pid and host of its holder written inside: a second run into the folder is
refused at once, naming that process. The kernel drops the lock when its process dies, so a
killed run's stale ``.lock`` blocks nothing. A folder that already holds a ``results.h5``
(complete, failed, interrupted or killed alike) is refused unless ``force``; a run that goes
ahead removes the results, figures and animation a previous run left in the folder, so no
stale figure sits beside new results.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import socket
from pathlib import Path

#: the animation ``tethernet run`` writes beside the results of a run with debris
ANIMATION = "capture.gif"
#: the standard figures ``tethernet run`` writes (``plots.standard_figures``): a run without
#: debris (deployment) gets the paper's Fig. 5, 6, 7, one with debris Fig. 8, 13 and the
#: energy balance
DEPLOYMENT_FIGURES = ("snapshots", "symmetric-groups", "thread-force")
CAPTURE_FIGURES = ("snapshots", "contact-count", "energy")
#: and, beside those, where a run has a drawstring or a tether (docs/model.md §14.6-14.7)
LINE_FIGURES = ("lines",)


class RunFolderError(RuntimeError):
    """The output folder cannot be used: not a folder, not writable, in use by another run,
    or holding a finished run (without ``force``)."""


def _previous_run_files(folder: Path) -> list[Path]:
    """What ``tethernet run`` leaves in ``folder``: the results, figures and animation."""
    names = ["results.h5", ANIMATION, *(f"{n}.png" for n in {*DEPLOYMENT_FIGURES,
                                                              *CAPTURE_FIGURES,
                                                              *LINE_FIGURES})]
    return [folder / name for name in names if (folder / name).is_file()]


def _status(path: Path) -> str:
    from .results import ResultsFileError, load

    try:
        return f"status {load(path).status}"
    except ResultsFileError:
        return "unreadable"


@contextlib.contextmanager
def claimed(folder: Path, force: bool = False):
    """Hold ``folder`` for one run (creating it); raise :class:`RunFolderError` before
    touching anything if it is in use, or holds a run and not ``force``."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise RunFolderError(f"output folder {folder} is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd = os.open(folder / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        raise RunFolderError(f"cannot use {folder} as the output folder: "
                             f"{exc.strerror}") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 256, 0).decode(errors="replace").strip() or "unknown"
            raise RunFolderError(f"output folder {folder} is in use by another run (process "
                                 f"{holder}); wait for it to end or choose another "
                                 "folder") from None
        results = folder / "results.h5"
        if results.exists() and not force:
            raise RunFolderError(f"output folder {folder} already holds a run ({results}, "
                                 f"{_status(results)}); pass --force (force=True) to replace "
                                 "it and its figures, or choose another folder")
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()} on {socket.gethostname()}\n".encode(), 0)
        for path in _previous_run_files(folder):
            path.unlink()
        yield folder
    finally:
        os.close(fd)  # releases the lock
