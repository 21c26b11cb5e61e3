"""The planner's kernels are never loaded from numba's cache with another version of the kernels
they call: numba keys a cached kernel on its own module's source only, so the module whose
kernels call into ``ecoacc.planning.kernel`` carries the SHA-256 of that module's source."""

from __future__ import annotations

import hashlib
import inspect

from ecoacc.planning import kernel, plan_kernels


def test_plan_kernels_carry_the_hash_of_the_kernels_they_call():
    source = inspect.getsourcefile(kernel)
    with open(source, "rb") as f:
        digest = hashlib.sha256(f.read()).hexdigest()
    assert plan_kernels.KERNEL_SOURCE_SHA256 == digest, (
        "src/ecoacc/planning/kernel.py changed: set KERNEL_SOURCE_SHA256 in plan_kernels.py to "
        f"{digest} (its cached kernels compile kernel.py's in)")
