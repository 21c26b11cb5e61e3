"""Whether the numba kernels are already in numba's on-disk cache (else the first call compiles).

A fresh install compiles the DP and traffic kernels on first use (about half a minute on two
cores), then loads them from numba's cache (``__pycache__`` next to the sources, or
``NUMBA_CACHE_DIR``) in well under a second. :func:`uncached_kernels` tells which would compile,
so that the CLI can say so once instead of appearing to hang.
"""

from __future__ import annotations

import importlib
import os

KERNEL_MODULES = ("ecoacc.planning.kernel", "ecoacc.planning.plan_kernels", "ecoacc.envs.traffic")


def uncached_kernels() -> list[str]:
    """Names (``module.function``) of the cached numba kernels with no entry in numba's cache.

    Reads numba's cache index of each (a numba internal: an index that is missing, or written
    for another version of the source, holds no entry; where the internal cannot be read, the
    kernel is not listed, so the worst case is a missing notice, never an error)."""
    from numba.core.registry import CPUDispatcher

    missing = []
    for modname in KERNEL_MODULES:
        mod = importlib.import_module(modname)
        for name, obj in vars(mod).items():
            if not isinstance(obj, CPUDispatcher) or obj.__module__ != modname:
                continue
            if obj.targetoptions.get("inline") == "always":  # compiled into its callers only
                continue
            try:
                cache_file = obj._cache._cache_file
                entries = cache_file._load_index() if os.path.exists(cache_file._index_path) else {}
            except Exception:  # noqa: BLE001 - not a cached kernel, or a numba without this internal
                continue
            if not entries:
                missing.append(f"{modname}.{name}")
    return missing
