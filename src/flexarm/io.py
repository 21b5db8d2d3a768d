"""Atomic file output: a crash never leaves a half-written report, log or figure.

Every file is written under a temporary name beside its target and renamed onto it when
complete (:func:`atomic_path`). The command line also keeps a :class:`OutputJournal` of
the files and folders one run creates, so that a run that fails takes them back (except
those it names in its message, :meth:`OutputJournal.keep`), and checks the output paths
before any work starts (:func:`check_output_dir`, :func:`check_output_file`).
"""

from __future__ import annotations

import json
import os
import pickle
import tempfile
import zipfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from flexarm.errors import FlexarmError

#: What numpy and the zip module raise for a file that is not the NPZ it should be (empty,
#: truncated, another format, pickled objects refused): a user error, not a bug.
READ_ERRORS = (OSError, ValueError, EOFError, KeyError, TypeError, zipfile.BadZipFile,
               pickle.UnpicklingError)


class OutputJournal:
    """The files and folders one run created, in order (see :func:`journal`)."""

    def __init__(self) -> None:
        self.files: list[Path] = []
        self.dirs: list[Path] = []
        self.kept: set[Path] = set()
        self.keep_all = False

    def keep(self, path: str | os.PathLike[str]) -> None:
        """Leave ``path`` in place if the run fails (its message names it)."""
        self.kept.add(Path(path).absolute())

    def rollback(self) -> list[Path]:
        """Remove the files this run created (not the kept ones) and then the folders it
        created that are left empty; returns what was removed."""
        gone: list[Path] = []
        if self.keep_all:
            return gone
        for f in reversed(self.files):
            if f in self.kept:
                continue
            try:
                f.unlink()
                gone.append(f)
            except FileNotFoundError:
                pass
            except OSError:  # pragma: no cover - e.g. a read-only medium after the write
                pass
        for d in sorted(set(self.dirs), key=lambda p: len(p.parts), reverse=True):
            try:
                d.rmdir()
                gone.append(d)
            except OSError:  # not empty (kept files, or other programs' files) or gone
                pass
        self.files, self.dirs = [], []
        return gone


_JOURNAL: OutputJournal | None = None


@contextmanager
def journal():
    """Record the outputs of the code inside (one command run) in a fresh
    :class:`OutputJournal`, yielded; the caller decides whether to roll it back."""
    global _JOURNAL
    outer, _JOURNAL = _JOURNAL, OutputJournal()
    try:
        yield _JOURNAL
    finally:
        _JOURNAL = outer


def keep_on_failure(path: str | os.PathLike[str]) -> None:
    """Mark ``path`` to survive the rollback of a failed run (see :class:`OutputJournal`)."""
    if _JOURNAL is not None:
        _JOURNAL.keep(path)


def keep_all_on_failure() -> None:
    """Keep everything this run writes even if it fails (a sweep's point records, which
    ``--resume`` reads back)."""
    if _JOURNAL is not None:
        _JOURNAL.keep_all = True


def ensure_dir(path: str | os.PathLike[str]) -> Path:
    """Create the folder ``path`` and its missing parents (recorded in the journal)."""
    p = Path(path)
    missing = []
    q = p.absolute()
    while not q.exists() and q != q.parent:
        missing.append(q)
        q = q.parent
    p.mkdir(parents=True, exist_ok=True)
    if _JOURNAL is not None:
        _JOURNAL.dirs.extend(missing)
    return p


def _first_existing(p: Path) -> Path:
    q = p
    while not q.exists() and q != q.parent:
        q = q.parent
    return q


def check_output_dir(path: str | os.PathLike[str], what: str = "--out") -> Path:
    """Raise :class:`FlexarmError` unless ``path`` is, or can be created as, a folder this
    process can write in: not an existing file, not under a file, names not too long, and
    a probe file can be created in its nearest existing folder (which catches read-only
    media and permissions for every user, root included). Creates nothing."""
    if str(path) == "":
        raise FlexarmError(f"{what}: empty path")
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise FlexarmError(f"{what} {str(path)!r}: is a file, not a folder")
    _check_dir(p, f"{what} {str(path)!r}")
    return p


def _check_dir(p: Path, prefix: str) -> None:
    base = _first_existing(p)
    if not base.is_dir():
        raise FlexarmError(f"{prefix}: {str(base)!r} is a file, not a folder")
    try:
        limit = os.pathconf(base, "PC_NAME_MAX")
    except (OSError, ValueError, AttributeError):  # pragma: no cover - not POSIX
        limit = 255
    for part in p.absolute().relative_to(base.absolute()).parts:
        if len(os.fsencode(part)) > limit:
            raise FlexarmError(f"{prefix}: a name longer than {limit} bytes")
    try:
        fd, probe = tempfile.mkstemp(prefix=".flexarm-probe-", dir=base)
    except OSError as exc:
        raise FlexarmError(f"{prefix}: cannot write in {str(base)!r} "
                           f"({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(probe)


#: Figure formats the commands write (matplotlib's raster and vector backends).
FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg", ".tif", ".tiff", ".webp", ".eps",
                   ".ps")


def check_output_file(path: str | os.PathLike[str], what: str,
                      suffixes: tuple[str, ...] | None = None) -> Path:
    """Raise :class:`FlexarmError` unless ``path`` can be written as a file: not a folder,
    its suffix one of ``suffixes`` (if given, case-insensitive), its folder writable (as
    :func:`check_output_dir`). Creates nothing."""
    p = Path(path)
    prefix = f"{what} {str(path)!r}"
    if str(path) == "" or p.name in ("", ".", ".."):
        raise FlexarmError(f"{what}: {str(path)!r} is not a file name")
    if p.is_dir():
        raise FlexarmError(f"{prefix}: is a folder, not a file")
    if suffixes is not None and p.suffix.lower() not in suffixes:
        raise FlexarmError(f"{prefix}: unknown file type {p.suffix or '(no suffix)'!r}; "
                           f"use {', '.join(suffixes[:3])}{', ...' if len(suffixes) > 3 else ''}")
    _check_dir(p.parent, prefix)
    return p


@contextmanager
def atomic_path(path: str | os.PathLike[str]):
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success.

    The temporary file keeps the target's suffix so that writers that dispatch on the
    extension (matplotlib, numpy) behave as for the final name. The target (if new) and
    the folders created for it are recorded in the active :func:`journal`.
    """
    target = Path(path)
    ensure_dir(target.parent)
    if target.is_dir():
        raise FlexarmError(f"cannot write {str(target)!r}: it is a folder")
    existed = target.exists()
    fd, tmp = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=target.suffix, dir=target.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        yield Path(tmp)
        os.replace(tmp, target)
        if _JOURNAL is not None and not existed:
            _JOURNAL.files.append(target.absolute())
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` to ``path`` atomically (UTF-8) and return the path."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays and complex numbers into plain JSON types.

    NaN and infinities become ``None`` so the output is strict JSON.
    """
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        f = float(obj)
        return f if np.isfinite(f) else None
    if isinstance(obj, complex):
        return [to_jsonable(obj.real), to_jsonable(obj.imag)]
    return obj


def dumps(obj: Any) -> str:
    """Strict JSON text of ``obj`` (see :func:`to_jsonable`)."""
    return json.dumps(to_jsonable(obj), indent=2, allow_nan=False)


def write_json(path: str | os.PathLike[str], obj: Any) -> Path:
    """Write ``obj`` as strict JSON to ``path`` atomically."""
    return write_text(path, dumps(obj) + "\n")


def save_figure(fig, path: str | os.PathLike[str], dpi: int = 120) -> Path:
    """Save a matplotlib figure atomically as PNG and release it (a pyplot-managed figure
    is closed; a plain ``matplotlib.figure.Figure`` needs no backend at all)."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight")
    if getattr(fig.canvas, "manager", None) is not None:
        import matplotlib.pyplot as plt

        plt.close(fig)
    return Path(path)
