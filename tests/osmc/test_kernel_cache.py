"""The on-disk cache of compiled kernels is invalid as soon as a source it can hold changes.

Oracles: the digest of the sources (computed here from the files); and a law compiled in
one process, its inlined helper changed, run again in a fresh process: its value must be
the new helper's (numba's own stamp, of the law's file alone, kept the old code).
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from numba.core import caching

import osmc
import sim.backends.periods
from osmc import kernel_cache, signals

OSMC = Path(osmc.__file__).resolve().parent
SIM = Path(sim.__file__).resolve().parent


def _digest(root: Path) -> str:
    h = hashlib.sha256()
    for f in sorted(root.rglob("*.py")):
        h.update(str(f.relative_to(root.parent)).encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def _stamp(py_func):
    return caching.CompileResultCacheImpl(py_func)._locator.get_source_stamp()


def test_an_osmc_kernel_is_stamped_with_every_osmc_source():
    assert _stamp(signals.sat.py_func) == (_digest(OSMC),)


def test_a_sim_function_is_stamped_with_osmc_and_sim():
    stamp = _stamp(sim.backends.periods.record.py_func)
    assert stamp == (_digest(OSMC), _digest(SIM))


def test_a_kernel_outside_the_packages_is_stamped_with_osmc_and_its_own_file():
    def twice(x):
        return 2.0 * x

    twice.__module__ = "__main__"  # a module outside any package: its own file
    setattr(twice, kernel_cache.MARK, True)
    here = Path(__file__).resolve()
    assert _stamp(twice) == (_digest(OSMC), kernel_cache.sources_digest(here))
    assert (
        kernel_cache.sources_digest(here)
        == hashlib.sha256(here.name.encode() + b"\0" + here.read_bytes() + b"\0").hexdigest()
    )


def test_another_librarys_function_keeps_numbas_stamp():
    def plain(x):
        return x

    plain.__module__ = "somebody_else"
    locator = caching.CompileResultCacheImpl(plain)._locator
    assert not isinstance(locator, kernel_cache._PackageStamp)


_HELPERS = """
from osmc.kernels import F8, kernel

@kernel(F8(F8), inline=True)
def gain(x):
    return {factor} * x
"""

_LAW = """
from osmc.kernels import F8, kernel
from userlaws.helpers import gain

@kernel(F8(F8))
def law(x):
    return gain(x) + 1.0
"""


@pytest.mark.subprocess
def test_a_changed_helper_recompiles_the_cached_law_that_inlined_it(tmp_path):
    pkg = tmp_path / "userlaws"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "law.py").write_text(textwrap.dedent(_LAW))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(OSMC.parent)])}
    env.pop("NUMBA_CACHE_DIR", None)  # in-tree: tmp_path/userlaws/__pycache__

    def value(factor: float) -> float:
        (pkg / "helpers.py").write_text(textwrap.dedent(_HELPERS.format(factor=factor)))
        out = subprocess.run(
            [sys.executable, "-c", "from userlaws.law import law; print(law(3.0))"],
            env=env, capture_output=True, text=True, check=True, timeout=300,
        )  # fmt: skip
        return float(out.stdout)

    assert value(2.0) == 7.0
    assert any((pkg / "__pycache__").glob("law.law-*.nbi"))  # cached
    assert value(5.0) == 16.0  # the law's file unchanged, its helper's not
