"""Benchmarks of hjreach against its peers (not part of the package; never run by CI)."""
