"""numba compilation for the 1 kHz control path.

The per-tick math (kinematics, estimation, QP matrices, L1, joint targets)
runs thousands of small-array operations per second; numpy's per-call
overhead dominates at that size, so those functions are compiled. Compiled
code is cached on disk, so only the first run pays the compile. numba
keys a cached function on its own source file only, so a change to a
function it calls in another module would leave stale machine code in use:
the cache lives in a folder named after a hash of every source of this
package (`NUMBA_CACHE_DIR`, unless already set), and any change starts a
fresh one. Setting A1STUDIO_NO_JIT=1 runs the same functions as plain Python
(slow, for debugging).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path


def _source_hash() -> str:
    """A hash of every Python source the compiled functions may call (this package and robot.py)."""
    here = Path(__file__).resolve().parent
    digest = hashlib.sha1()
    for path in sorted([*here.glob("*.py"), here.parent / "robot.py"]):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


if "NUMBA_CACHE_DIR" not in os.environ:
    cache_root = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "a1studio" / "numba"
    os.environ["NUMBA_CACHE_DIR"] = str(cache_root / _source_hash())

if os.environ.get("A1STUDIO_NO_JIT") == "1":

    def njit(function=None, **_options):
        """No compilation (A1STUDIO_NO_JIT=1): the plain Python function."""
        return function if function is not None else (lambda f: f)
else:
    import numba
    import numba.core.config

    numba.core.config.reload_config()  # numba may have been imported before the cache folder was set

    def njit(function=None, **options):
        """numba.njit, cached on disk and without the GIL; usable bare or with options."""
        options = {"cache": True, "nogil": True, **options}
        if function is None:
            return lambda f: numba.njit(**options)(f)
        return numba.njit(**options)(function)
