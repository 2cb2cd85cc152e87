"""Benchmarks of hjreach against its peers (not part of the package; never run by CI)."""

from hjreach.runtime import configure_threads as _configure_threads  # noqa: E402

_configure_threads()  # the benchmarks are programs: the same thread wait policy as the CLI
