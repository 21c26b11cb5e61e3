"""Whether the numba kernels are already in numba's on-disk cache (else the first call compiles).

A fresh install compiles the DP and traffic kernels on first use (about half a minute on two
cores), then loads them from numba's cache (``__pycache__`` next to the sources, or
``NUMBA_CACHE_DIR``) in well under a second. :func:`uncached_kernels` tells which would compile,
and :func:`notice_once` logs one warning per process before the first planner or traffic
model runs them, so that a first run says why it pauses instead of appearing to hang.
"""

from __future__ import annotations

import logging
import os
import sys
import threading

_KERNEL_MODULES: list[str] = []  # modules of cached numba kernels, registered by themselves


def register_kernels(module_name: str) -> None:
    """Count the cached numba kernels of ``module_name`` (a module calls it with ``__name__``)."""
    if module_name not in _KERNEL_MODULES:
        _KERNEL_MODULES.append(module_name)


def uncached_kernels() -> list[str]:
    """Names (``module.function``) of the registered modules' cached numba kernels with no entry
    in numba's cache.

    Reads numba's cache index of each (a numba internal: an index that is missing, or written
    for another version of the source, holds no entry; where the internal cannot be read, the
    kernel is not listed, so the worst case is a missing notice, never an error)."""
    from numba.core.registry import CPUDispatcher

    missing = []
    for modname in _KERNEL_MODULES:
        mod = sys.modules.get(modname)
        if mod is None:
            continue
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


logger = logging.getLogger(__name__)
_noticed = False
_notice_lock = threading.Lock()
NOTICE = "compiling {n} numba kernels on first use (once: about half a minute; cached after)"


def notice_once() -> bool:
    """Log :data:`NOTICE` (a warning: on stderr when logging is not configured) the first time
    this process finds kernels that will compile; returns whether it logged now."""
    global _noticed
    with _notice_lock:
        if _noticed:
            return False
        _noticed = True
    missing = uncached_kernels()
    if missing:
        logger.warning(NOTICE.format(n=len(missing)))
    return bool(missing)
