"""numba compilation for the 1 kHz control path.

The per-tick math (kinematics, estimation, QP matrices, L1, joint targets)
runs thousands of small-array operations per second; numpy's per-call
overhead dominates at that size, so those functions are compiled. Compiled
code is cached next to the sources, so only the first run pays the compile.
Setting A1STUDIO_NO_JIT=1 runs the same functions as plain Python (slow,
for debugging).
"""

from __future__ import annotations

import os

if os.environ.get("A1STUDIO_NO_JIT") == "1":
    def njit(function=None, **_options):
        """No compilation (A1STUDIO_NO_JIT=1): the plain Python function."""
        return function if function is not None else (lambda f: f)
else:
    import numba

    def njit(function=None, **options):
        """numba.njit, cached on disk and without the GIL; usable bare or with options."""
        options = {"cache": True, "nogil": True, **options}
        if function is None:
            return lambda f: numba.njit(**options)(f)
        return numba.njit(**options)(function)
