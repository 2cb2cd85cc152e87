"""Generated, cached numba modules.

Numba's on-disk cache cannot key a function on a jitted function passed as an argument
(the argument's type names one process's dispatcher object), and closures over dispatchers
are not cached either.  So the solver writes, once per game, a small Python module that
imports the game's Hamiltonian by name and holds the fused stage kernel; that module lives
in a cache folder and numba caches it like any other file.

The file name carries a hash of the generated source *and* of the source files it depends
on (the game's module and the solver's stencils), so editing any of them produces a new
module instead of a stale cache hit.  Files are written atomically (temp file + rename).

The folder is ``$HJREACH_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/hjreach`` or
``~/.cache/hjreach``, falling back to the system temporary folder if that is not writable.
"""
from __future__ import annotations

import hashlib
import importlib.util
import inspect
import os
import sys
import tempfile
from pathlib import Path

__all__ = ["cache_dir", "load_generated_module", "source_hash"]

_loaded: dict = {}


def cache_dir() -> Path:
    env = os.environ.get("HJREACH_CACHE_DIR")
    if env:
        base = Path(env)
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        base = (Path(xdg) if xdg else Path.home() / ".cache") / "hjreach"
    for candidate in (base, Path(tempfile.gettempdir()) / f"hjreach-{os.getuid() if hasattr(os, 'getuid') else 'user'}"):
        try:
            path = candidate / "kernels"
            path.mkdir(parents=True, exist_ok=True)
            probe = path / f".probe-{os.getpid()}"
            probe.write_text("")
            probe.unlink()
            return path
        except OSError:
            continue
    raise OSError("no writable folder for generated kernels; set HJREACH_CACHE_DIR")


def source_hash(obj) -> str:
    """Hash of the source file defining ``obj`` (a module or function); '' if unknown."""
    try:
        path = inspect.getsourcefile(obj)
        with open(path, "rb") as fh:
            return hashlib.sha256(fh.read()).hexdigest()[:16]
    except (TypeError, OSError):
        return ""


def load_generated_module(prefix: str, source: str, depends=()):
    """Write ``source`` as a module in the cache folder (once) and import it.

    ``depends``: extra strings (e.g. source hashes) folded into the file name.
    """
    digest = hashlib.sha256("\n".join([source, *depends]).encode()).hexdigest()[:20]
    name = f"hjreach_generated_{prefix}_{digest}"
    if name in _loaded:
        return _loaded[name]
    folder = cache_dir()
    path = folder / f"{name}.py"
    if not path.exists() or path.read_text() != source:
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
        try:
            with os.fdopen(fd, "w") as fh:
                fh.write(source)
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    _loaded[name] = module
    return module
