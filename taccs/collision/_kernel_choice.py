"""Private: whether the compiled (numba) clearance kernel serves a call, and getting it compiled.

numba is a dependency, so the kernel is normally there; the numpy pipeline stays the reference and the
fallback (numba missing or failing, or ``TACCS_KERNELS=numpy``). numba caches the machine code
(``cache=True``) next to the sources, or in its user-wide cache directory when that is read-only
(``NUMBA_CACHE_DIR`` overrides both), so only the first use on a machine compiles. That compile takes
several seconds, more than a whole planning run, so it is not waited for: the first call with a cold cache
starts it in a background thread and the numpy reference (the same results to ~1e-15) serves the calls until
it is ready; at exit the process waits for it, so that the cache is written once. With a warm cache the
kernel loads at once. ``TACCS_KERNELS=sync`` compiles synchronously (tests use :func:`wait_compiled`).
"""

from __future__ import annotations

import atexit
import os
import threading
import warnings
from collections.abc import Callable

_LOCK = threading.Lock()
_STATE: dict = {"kernel": None, "thread": None, "failed": False}


def _mode() -> str:
    return os.environ.get("TACCS_KERNELS", "auto").lower()


def _import():
    try:
        from taccs.collision import _compiled
    except Exception as exc:  # numba absent or broken: same results, slower
        warnings.warn(f"compiled clearance kernel unavailable ({exc}); using numpy", stacklevel=3)
        _STATE["failed"] = True
        return None
    return _compiled


def kernel(args: tuple) -> Callable | None:
    """The compiled ``evaluate_batch`` for arguments like ``args``, or ``None`` while it is not ready."""
    ready = _STATE["kernel"]
    if ready is not None or _STATE["failed"] or _STATE["thread"] is not None or _mode() == "numpy":
        return ready
    with _LOCK:
        if _STATE["kernel"] is not None or _STATE["thread"] is not None or _STATE["failed"]:
            return _STATE["kernel"]
        mod = _import()
        if mod is None:
            return None
        import numba

        disp = mod.evaluate_batch
        sig = tuple(numba.typeof(a) for a in args)
        try:
            cached = disp._cache.load_overload(sig, disp.targetctx) is not None
        except Exception:  # an internal of numba changed: decide by compiling
            cached = False
        if cached or _mode() == "sync":
            _compile(disp, sig)
            return _STATE["kernel"]
        thread = threading.Thread(target=_compile, args=(disp, sig), name="taccs-jit", daemon=True)
        _STATE["thread"] = thread
        thread.start()
        atexit.register(thread.join)
        return None


def _compile(disp, sig) -> None:
    try:
        disp.compile(sig)
    except Exception as exc:
        warnings.warn(f"compiling the clearance kernel failed ({exc}); using numpy", stacklevel=2)
        _STATE["failed"] = True
        return
    _STATE["kernel"] = disp


def wait_compiled(args: tuple) -> Callable | None:
    """The compiled kernel, compiling it now (or waiting for the background compile) if needed."""
    k = kernel(args)
    thread = _STATE["thread"]
    if k is None and thread is not None:
        thread.join()
    if _STATE["kernel"] is None and not _STATE["failed"] and _mode() != "numpy":
        mod = _import()
        if mod is not None:
            import numba

            _compile(mod.evaluate_batch, tuple(numba.typeof(a) for a in args))
    return _STATE["kernel"]
