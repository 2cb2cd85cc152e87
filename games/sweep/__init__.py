"""Parameter sweeps on Dask: ``hjreach sweep SPEC.toml --out DIR`` and its Python API.

A sweep is a base scenario plus axes to vary (:mod:`games.sweep.spec`); each case is a Dask task
that solves, checks and measures one scenario (:mod:`games.sweep.task`); :mod:`games.sweep.engine`
runs them on a LocalCluster or a cluster by address and keeps the summary table
(:mod:`games.sweep.table`) as cases finish; :mod:`games.sweep.plots` draws measure-vs-axis lines
and phase maps.  The sweep layer names no game: it builds cases through
:mod:`games.sweep.adapter` and asks a game what else it knows through the sweep hooks of the
Game contract (:mod:`games.base`: derived axes, summary columns, phase-map curves, reference
limits).

Dask and pyarrow are imported only when a sweep runs (the ``sweep`` extra), so ``hjreach solve``
does not pay for them::

    from games.sweep import load_spec, run_sweep
    outcome = run_sweep(load_spec("hc-phase-map"), "out/phase", workers=2)
    print(outcome.summary())
"""
from .spec import Case, SweepSpec, load_spec, shipped_specs, spec_from_dict

__all__ = ["Case", "SweepSpec", "load_spec", "shipped_specs", "spec_from_dict", "run_sweep", "make_plots",
           "read_summary"]


def run_sweep(*args, **kwargs):
    """See :func:`games.sweep.engine.run_sweep`."""
    from .engine import run_sweep as _run

    return _run(*args, **kwargs)


def make_plots(*args, **kwargs):
    """See :func:`games.sweep.plots.make_plots`."""
    from .plots import make_plots as _plots

    return _plots(*args, **kwargs)


def read_summary(out_dir):
    """See :func:`games.sweep.table.read_summary`."""
    from .table import read_summary as _read

    return _read(out_dir)
