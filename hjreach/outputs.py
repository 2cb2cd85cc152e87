"""Checks on where output goes, made before any heavy work (one copy for every layer).

* :func:`check_output_dir`: a folder that exists and is writable, or can be created;
* :func:`check_output_path`: a file name with an allowed suffix in a writable folder.

Both raise :class:`hjreach.InputError` naming the option (``--out`` by default) and the path.
Writability is tested by creating and removing a probe file (``os.access`` says yes to root
on read-only and virtual file systems such as ``/proc``).  An empty path, a suffix in another
case than the writers accept (they compare in lower case), and a name that is only a suffix
(``.npz``) are refused here, not after the work.  Files themselves are written atomically
with :func:`hjreach.atomic_write`.
"""
from __future__ import annotations

import os
import tempfile

from .errors import InputError

__all__ = ["check_output_dir", "check_output_path"]


def _probe(folder: str, option: str):
    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".hjreach-probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(f"{option}: cannot write into folder {folder!r} ({exc.strerror or exc})") from None


def check_output_dir(path, option: str = "--out") -> str:
    """An output folder: existing and writable, or creatable (its nearest existing parent writable).

    Returns ``path`` unchanged (as a string); nothing is created (a probe file is created
    and removed).
    """
    path = os.fspath(path)
    if not path.strip():
        raise InputError(f"{option} must name a folder, got {path!r}")
    absolute = os.path.abspath(path)
    if os.path.exists(absolute):
        if not os.path.isdir(absolute):
            raise InputError(f"{option}: {path!r} exists and is not a folder")
        _probe(absolute, option)
        return path
    parent = absolute
    while not os.path.exists(parent):
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent):
        raise InputError(f"{option}: cannot create folder {path!r} ({parent!r} is not a folder)")
    _probe(parent, option)
    return path


def check_output_path(path, suffix, option: str = "--out") -> str:
    """Refuse an output file with the wrong suffix, no name before it, that is a folder, or
    whose folder is missing or not writable.  ``suffix``: one suffix or a tuple (compared in
    lower case)."""
    path = os.fspath(path)
    suffixes = (suffix,) if isinstance(suffix, str) else tuple(suffix)
    if not path.strip():
        raise InputError(f"{option} must be a file name ending in {' or '.join(suffixes)}, got {path!r}")
    stem, ext = os.path.splitext(os.path.basename(path))
    if ext.lower() not in suffixes:
        raise InputError(f"{option} must end in {' or '.join(suffixes)}, got {path!r}")
    if not stem:
        raise InputError(f"{option} needs a file name before {ext!r}, got {path!r}")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise InputError(f"{option}: folder {folder!r} does not exist")
    if os.path.isdir(path):
        raise InputError(f"{option}: {path!r} is a folder")
    _probe(folder, option)
    return path
