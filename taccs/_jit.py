"""Private: a numba kernel that serves calls once it is compiled, without making a first call wait for it.

numba is a dependency, so the kernels are normally there; each keeps a numpy (or pure-Python) reference that
stays the fallback (numba missing or failing, or ``TACCS_KERNELS=numpy``) and that the tests compare the
kernel with. numba caches the machine code (``cache=True``) next to the sources, or in its user-wide cache
directory when that is read-only (``NUMBA_CACHE_DIR`` overrides both), so only the first use on a machine
compiles. A compile takes seconds, more than a whole planning run, so it is not waited for: the first call
with a cold cache starts it in a background thread and the reference serves the calls until it is ready; at
exit the process waits for it, so that the cache is written once. With a warm cache the kernel loads at once
(a few ms). ``TACCS_KERNELS=sync`` compiles synchronously (tests use :meth:`LazyKernel.wait`).

A kernel is compiled for one signature: an explicit one given at construction (then further compiles are
disabled, so a call with other argument types raises ``TypeError`` instead of stalling for the compiler),
or that of the first call's arguments (``numba.typeof``).

This module sits below every layer (it imports nothing of taccs): the collision and the kinematics kernels
both use it.
"""

from __future__ import annotations

import atexit
import importlib
import os
import threading
import warnings
from collections.abc import Callable


def mode() -> str:
    """``TACCS_KERNELS``: ``auto`` (default), ``numpy`` (never the compiled kernels) or ``sync``."""
    return os.environ.get("TACCS_KERNELS", "auto").lower()


class LazyKernel:
    """One numba dispatcher, compiled on first use (in the background when numba's cache is cold).

    Args:
        module: dotted name of the module defining the ``@njit(cache=True)`` function (imported on first use,
            so that importing taccs does not import numba).
        function: the function's name in that module.
        label: what warnings call it (``"clearance"`` -> "compiled clearance kernel unavailable ...").
        signature: an explicit numba signature (a string such as ``"int64(float64[::1])"``), or ``None`` for
            that of the first call's arguments.
    """

    def __init__(self, module: str, function: str, label: str, signature: str | None = None) -> None:
        self.module = module
        self.function = function
        self.label = label
        self.signature = signature
        self._lock = threading.Lock()
        self._kernel: Callable | None = None
        self._thread: threading.Thread | None = None
        self._failed = False

    def _dispatcher(self):  # noqa: ANN202 - a numba Dispatcher
        try:
            mod = importlib.import_module(self.module)
        except Exception as exc:  # numba absent or broken: same results, slower
            warnings.warn(
                f"compiled {self.label} kernel unavailable ({exc}); using the reference", stacklevel=4
            )
            self._failed = True
            return None
        return getattr(mod, self.function)

    def _signature(self, args: tuple):  # noqa: ANN202 - a numba signature
        import numba
        from numba.core import sigutils

        if self.signature is None:
            return tuple(numba.typeof(a) for a in args)
        arg_types, return_type = sigutils.normalize_signature(self.signature)
        # The same object for the cache lookup and the compile: numba keys its disk cache on it.
        return arg_types if return_type is None else return_type(*arg_types)

    def get(self, args: tuple = ()) -> Callable | None:
        """The compiled kernel, or ``None`` while it is not ready (or unavailable); never blocks on a compile.

        Args:
            args: arguments like those of the calls (only read when no explicit signature was given).
        """
        ready = self._kernel
        if ready is not None or self._failed or self._thread is not None or mode() == "numpy":
            return ready
        with self._lock:
            if self._kernel is not None or self._thread is not None or self._failed:
                return self._kernel
            disp = self._dispatcher()
            if disp is None:
                return None
            sig = self._signature(args)
            try:
                cached = disp._cache.load_overload(sig, disp.targetctx) is not None
            except Exception:  # an internal of numba changed: decide by compiling
                cached = False
            if cached or mode() == "sync":
                self._compile(disp, sig)
                return self._kernel
            thread = threading.Thread(
                target=self._compile, args=(disp, sig), name=f"taccs-jit-{self.label}", daemon=True
            )
            self._thread = thread
            thread.start()
            atexit.register(thread.join)
            return None

    def _compile(self, disp, sig) -> None:  # noqa: ANN001
        try:
            disp.compile(sig)
            if self.signature is not None:
                disp.disable_compile()
        except Exception as exc:
            warnings.warn(
                f"compiling the {self.label} kernel failed ({exc}); using the reference", stacklevel=2
            )
            self._failed = True
            return
        self._kernel = disp

    def wait(self, args: tuple = ()) -> Callable | None:
        """The compiled kernel, compiling it now (or waiting for the background compile) if needed.

        ``None`` only if numba is unavailable, the compile failed, or ``TACCS_KERNELS=numpy``.
        """
        k = self.get(args)
        thread = self._thread
        if k is None and thread is not None:
            thread.join()
        if self._kernel is None and not self._failed and mode() != "numpy":
            disp = self._dispatcher()
            if disp is not None:
                self._compile(disp, self._signature(args))
        return self._kernel
