"""Checks on where output goes, made before any heavy work (one copy for every layer).

* :func:`check_output_dir`: a folder that exists and is writable, or can be created;
* :func:`check_output_path`: a file name with an allowed suffix in a writable folder.

Both raise :class:`hjreach.InputError` naming the option (``--out`` by default) and the path.
Files themselves are written atomically with :func:`hjreach.atomic_write`.
"""
from __future__ import annotations

import os

from .errors import InputError

__all__ = ["check_output_dir", "check_output_path"]


def check_output_dir(path, option: str = "--out") -> str:
    """An output folder: existing and writable, or creatable (its nearest existing parent writable).

    Returns ``path`` unchanged (as a string); nothing is created.
    """
    path = os.fspath(path)
    absolute = os.path.abspath(path)
    if os.path.exists(absolute):
        if not os.path.isdir(absolute):
            raise InputError(f"{option}: {path!r} exists and is not a folder")
        if not os.access(absolute, os.W_OK):
            raise InputError(f"{option}: folder {path!r} is not writable")
        return path
    parent = absolute
    while not os.path.exists(parent):
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent) or not os.access(parent, os.W_OK):
        raise InputError(f"{option}: cannot create folder {path!r} ({parent!r} is not a writable folder)")
    return path


def check_output_path(path, suffix, option: str = "--out") -> str:
    """Refuse an output file with the wrong suffix, that is a folder, or whose folder is
    missing or not writable.  ``suffix``: one suffix or a tuple (compared in lower case)."""
    path = os.fspath(path)
    suffixes = (suffix,) if isinstance(suffix, str) else tuple(suffix)
    if not path.lower().endswith(suffixes):
        raise InputError(f"{option} must end in {' or '.join(suffixes)}, got {path!r}")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise InputError(f"{option}: folder {folder!r} does not exist")
    if not os.access(folder, os.W_OK):
        raise InputError(f"{option}: folder {folder!r} is not writable")
    if os.path.isdir(path):
        raise InputError(f"{option}: {path!r} is a folder")
    return path
