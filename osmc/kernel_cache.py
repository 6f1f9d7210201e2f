"""When numba's cached machine code of a kernel is still valid: a stamp over the sources.

numba keeps a compiled function on disk with a stamp of its own source file, and loads it
again while that file is unchanged. A kernel, though, has inlined the helpers it calls
from other modules (``osmc.signals.sat``, ``osmc.kernels.dot``, ``sim.backends.periods.
record``, ...) and baked in their module constants: after a change there, the cached code
of every caller still computes the old arithmetic (measured: ``sat`` changed to return
2 y, a cached sliding-mode law went on returning the old u), or, where a constant is a
field index of the MuJoCo loop's context vector, reads the wrong address and ends the
process.

So the stamp of a function compiled in ``osmc`` is a digest of every ``.py`` file of
``osmc``, and that of one compiled in ``sim`` (or by :func:`osmc.kernels.kernel` in any
other package or module: a user's law inlines osmc's helpers too) the digests of osmc's
files and of its own package's (or its own file's): deterministic for a function
wherever the import order puts it, and invalid as soon as anything it can have compiled
in has changed. The price: a change to any file of osmc recompiles every kernel once
(about 20 s here); reading the sources for the digests costs about 12 ms a process.

Installed with :func:`install`, which puts three locators in front of numba's: its own
(``$NUMBA_CACHE_DIR``), in-tree (``__pycache__`` where writable) and user-wide ones, the
same places numba would choose, with the stamp above; any other function keeps numba's.
"""

from __future__ import annotations

import functools
import hashlib
import sys
from pathlib import Path

from numba.core import caching

__all__ = ["MARK", "install", "sources_digest"]

MARK = "_osmc_kernel"  # set on a function compiled by osmc.kernels.kernel
_OSMC = Path(__file__).resolve().parent


@functools.cache
def sources_digest(root: Path) -> str:
    """SHA-256 of every ``.py`` file below ``root`` (or of ``root``, a file): the sorted
    relative paths and contents."""
    files = [root] if root.is_file() else sorted(root.rglob("*.py"))
    h = hashlib.sha256()
    for f in files:
        h.update(str(f.relative_to(root.parent)).encode())
        h.update(b"\0")
        h.update(f.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def _roots(py_func, py_file: str) -> tuple[Path, ...] | None:
    """The sources a function's compiled code can hold: osmc's, and for a function of
    another package (sim, a user's package of laws) that package's folder, or the file of
    a module outside any package; None for a function neither in osmc or sim nor compiled
    by ``osmc.kernels.kernel`` (numba's own stamp then)."""
    top = (getattr(py_func, "__module__", None) or "").partition(".")[0]
    here = Path(py_file).resolve()
    if top == "osmc" and here.is_relative_to(_OSMC):
        return (_OSMC,)
    if top != "sim" and not getattr(py_func, MARK, False):
        return None
    folder = getattr(sys.modules.get(top), "__path__", None)
    return (_OSMC, Path(next(iter(folder))).resolve() if folder else here)


class _PackageStamp:
    """The stamp of :func:`_roots` (a mixin for numba's source-file locators)."""

    _roots: tuple[Path, ...]

    def get_source_stamp(self):
        return tuple(sources_digest(r) for r in self._roots)

    @classmethod
    def from_function(cls, py_func, py_file):
        roots = _roots(py_func, py_file)
        if roots is None:
            return None
        self = super().from_function(py_func, py_file)
        if self is not None:
            self._roots = roots
        return self


class _UserProvided(_PackageStamp, caching.UserProvidedCacheLocator):
    pass


class _InTree(_PackageStamp, caching.InTreeCacheLocator):
    pass


class _UserWide(_PackageStamp, caching.UserWideCacheLocator):
    pass


def install() -> None:
    """Put the locators in front of numba's (once; before the first kernel compiles)."""
    classes = caching.CacheImpl._locator_classes
    if _UserProvided not in classes:
        classes[:0] = [_UserProvided, _InTree, _UserWide]
