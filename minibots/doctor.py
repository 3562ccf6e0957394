"""``minibots doctor``: what this installation runs on, and whether its kernels are ready."""

from __future__ import annotations

import os
import platform
import time
from importlib import metadata
from collections.abc import Iterator

CORE = ("numpy", "numba", "llvmlite", "pandas", "matplotlib", "typer", "pyyaml")
OPTIONAL = {"pettingzoo": "envs", "gymnasium": "envs", "dask": "dist", "distributed": "dist"}
# The compiled training entry points of the lone robot and of four robots (other robot
# counts have one more, learning.train_chunk); when their cache entries exist a start is warm.
ENTRY_POINTS = ("learning.train_chunk_one", "learning.train_chunk_four",
                "learning.evaluate_runs")


def _version(package: str) -> str | None:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def cache_state() -> tuple[str, list[str], int]:
    """(kernel cache folder, cached entry points, stale sibling folders of older sources)."""
    from .kernels import CACHE_DIR

    names = [p.name for p in CACHE_DIR.rglob("*.nbi")] if CACHE_DIR.exists() else []
    cached = [e for e in ENTRY_POINTS if any(n.startswith(e + "-") for n in names)]
    stale = [p for p in CACHE_DIR.parent.glob("minibots-*") if p != CACHE_DIR]
    return str(CACHE_DIR), cached, len(stale)


def report(warm: bool = False) -> Iterator[str]:
    """Lines of the doctor's report; with ``warm``, compile (or load) the kernels first."""
    from . import __version__
    from .rundir import git_revision

    yield f"minibots {__version__} (git {git_revision() or 'not a checkout'})"
    yield f"python {platform.python_version()} on {platform.platform()}"
    yield "packages: " + ", ".join(f"{p} {_version(p)}" for p in CORE)
    for package, extra in OPTIONAL.items():
        version = _version(package)
        yield (f"  {package} {version}" if version else
               f"  {package}: not installed (pip install 'minibots[{extra}]')")
    import numba

    yield (f"cpus: {os.cpu_count()}; numba threads: {numba.get_num_threads()} of "
           f"NUMBA_NUM_THREADS={numba.config.NUMBA_NUM_THREADS}")
    folder, cached, stale = cache_state()
    if warm or len(cached) == len(ENTRY_POINTS):
        tic = time.perf_counter()
        _tiny_training()
        seconds = time.perf_counter() - tic
        action = "loaded" if len(cached) == len(ENTRY_POINTS) else "compiled"
        yield f"kernels: {action} in {seconds:.1f} s; threading layer {numba.threading_layer()}"
        folder, cached, stale = cache_state()
    else:
        yield (f"threading layer: chosen at the first parallel run (configured: "
               f"{numba.config.THREADING_LAYER})")
    if len(cached) == len(ENTRY_POINTS):
        state = "warm"
    elif cached:
        state = (f"partly warm: {len(cached)} of {len(ENTRY_POINTS)} entry points cached; the "
                 f"first training compiles the others (`minibots doctor --warm` does it now)")
    else:
        state = ("cold: the first training compiles the kernels (about 40 s; "
                 "`minibots doctor --warm` does it now)")
    yield f"kernel cache: {folder} ({state})"
    if stale:
        yield f"  {stale} folders of older kernel sources beside it (safe to delete)"


def _tiny_training() -> None:
    from .config import from_dict
    from .training import train

    for scenario in ("single", "a"):
        train(from_dict({"scenario": scenario, "train": {"runs": 1, "episodes": 2},
                         "eval": {"episodes": 1, "curve_points": 0}}))
