"""Private: a numba kernel that serves calls once it is compiled, without making a first call wait for it.

numba is a dependency, so the kernels are normally there; each keeps a numpy (or pure-Python) reference that
stays the fallback (numba missing or failing, or ``TACCS_KERNELS=numpy``) and that the tests compare the
kernel with. numba caches the machine code (``cache=True``) next to the sources, or in its user-wide cache
directory when that is read-only (``NUMBA_CACHE_DIR`` overrides both), so only the first use on a machine
compiles. A compile takes seconds, more than a whole planning run, so it is not waited for: the first call
with a cold cache starts it in the background and the reference serves the calls until it is ready; at exit
the process waits for it, so that the cache is written once. With a warm cache the kernel loads at once
(a few ms). ``TACCS_KERNELS=sync`` compiles synchronously (tests use :meth:`LazyKernel.wait`).

Where the compile runs: for kernels given a :class:`CompileProcess` (an explicit signature), in a child
process that compiles a group of kernels into numba's cache, which this process then loads (milliseconds);
otherwise in a thread of this process. numba's compiler is mostly Python and holds the GIL, so a compile
thread slows the planning beside it by about the compile's length; a child process runs on another core. One
child runs at a time, the most urgent group first (``priority``; the clearance kernels before the IK
kernels): two at once would share the one free core of a two-core machine and both arrive late. When no core
is spare beside this process, the children wait (:func:`_spare_core`): until exit, or ``DEFER_SECONDS`` into a
longer run. At exit the process waits for the running child and compiles the queued groups, so that one run
leaves a warm cache behind.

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
import subprocess
import sys
import threading
import time
import warnings
from collections.abc import Callable, Sequence

#: Seconds between two looks at whether a compiling child process has finished.
_POLL_INTERVAL = 0.05


def mode() -> str:
    """``TACCS_KERNELS``: ``auto`` (default), ``numpy`` (never the compiled kernels) or ``sync``."""
    return os.environ.get("TACCS_KERNELS", "auto").lower()


class _CompilerLockTry:
    """Take numba's compiler lock if it is free (``with ... as got``): held by a compile thread (the clearance
    kernel's), even a cache lookup would wait for that whole compile, so the caller does something else."""

    def __enter__(self) -> bool:
        try:
            from numba.core.compiler_lock import global_compiler_lock

            self._lock = global_compiler_lock._lock  # an RLock: numba's own acquires inside still succeed
        except Exception:  # an internal of numba changed: go ahead, as before
            self._lock = None
            return True
        return self._lock.acquire(blocking=False)

    def __exit__(self, *exc: object) -> None:
        if self._lock is not None and self._lock._is_owned():
            self._lock.release()


def _signature_of(spec: str):  # noqa: ANN202 - a numba signature
    """The numba signature of an explicit signature string, the same object in parent and child."""
    from numba.core import sigutils

    arg_types, return_type = sigutils.normalize_signature(spec)
    # numba keys its disk cache on this object: built the same way for the lookup and the compile.
    return arg_types if return_type is None else return_type(*arg_types)


class CompileProcess:
    """One child process compiling a group of kernels of one module into numba's disk cache.

    Args:
        module: dotted name of the module defining the kernels.
        kernels: ``(function, signature)`` pairs, explicit signatures.
        priority: queue order among groups waiting for a child (lower first).
    """

    def __init__(self, module: str, kernels: Sequence[tuple[str, str]], priority: int = 0) -> None:
        self.module = module
        self.kernels = tuple(kernels)
        self.priority = priority
        self._proc: subprocess.Popen | None = None
        self._queued = False
        self._failed = False
        self._next_poll = 0.0

    def start(self) -> bool:
        """Queue the child (once) and start it if no other child runs; whether it is queued, running or done
        (False: it could not be started)."""
        with _QUEUE_LOCK:
            if self._proc is None and not self._queued and not self._failed:
                self._queued = True
                if _STATE["first_queued"] is None:
                    _STATE["first_queued"] = time.monotonic()
                    _STATE["defer"] = not _spare_core()
                    atexit.register(_drain)
                _QUEUE.append(self)
                _advance()
            return not self._failed

    def _spawn(self) -> bool:
        env = dict(os.environ)
        # the child must import the same source files (numba's cache is keyed on their paths)
        env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p)
        argv = [sys.executable, "-m", "taccs._jit", self.module]
        for name, sig in self.kernels:
            argv += [name, sig]
        try:
            self._proc = subprocess.Popen(
                argv, env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
            )
        except OSError:
            self._failed = True
            return False
        return True

    def finished(self) -> bool:
        """Whether the child has exited (looked at no more often than every 50 ms); a queued child is started
        here once the one before it has exited."""
        if self._proc is not None and self._proc.returncode is not None:
            return True
        now = time.monotonic()
        if now < self._next_poll:
            return False
        self._next_poll = now + _POLL_INTERVAL
        with _QUEUE_LOCK:
            _advance()
            if self._failed:
                return True  # never ran: the caller's fallback (a thread) takes over
            return self._proc is not None and self._proc.poll() is not None

    def wait(self) -> None:
        """Wait for the child (starting it after those queued before it), if it was queued."""
        with _QUEUE_LOCK:
            _STATE["defer"] = False  # a caller waiting wants the kernel now
        while True:
            with _QUEUE_LOCK:
                _advance()
                proc, running = self._proc, _RUNNING[0]
                if proc is not None or not self._queued:
                    break
            if running is not None and running._proc is not None:
                running._proc.wait()
        if proc is not None:
            proc.wait()


#: Groups waiting for their child, and the group whose child runs (or ran last); under _QUEUE_LOCK.
_QUEUE: list[CompileProcess] = []
_RUNNING: list[CompileProcess | None] = [None]
_QUEUE_LOCK = threading.RLock()
#: When the first group was queued, and whether its children wait (see _spare_core); under _QUEUE_LOCK.
_STATE: dict = {"first_queued": None, "defer": False}
#: Seconds a process runs on the references before its compile children start, when no core is spare.
DEFER_SECONDS = 10.0


def _spare_core() -> bool:
    """Whether a core is idle beside this process (cores available minus the load average >= 1).

    If not (a two-core machine, or one loaded by other work), a compile child would take its CPU from this
    process: the compile (10-20 s of CPU for all kernels) cannot end within a typical planning run (1-5 s),
    and the run would only get slower, by a third on this project's two-core test machine. Its children then
    start at exit, or after DEFER_SECONDS for a longer-running process (where the kernels pay off)."""
    try:
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
        return cores - os.getloadavg()[0] >= 1.0
    except (OSError, AttributeError):  # no load average (Windows): assume a loaded machine
        return False


def _advance() -> None:
    """Start the most urgent queued group if no child runs and none is deferred (with _QUEUE_LOCK held)."""
    running = _RUNNING[0]
    if running is not None and running._proc is not None and running._proc.poll() is None:
        return
    if _STATE["defer"]:
        if time.monotonic() - _STATE["first_queued"] < DEFER_SECONDS:
            return
        _STATE["defer"] = False
    while _QUEUE:
        nxt = min(_QUEUE, key=lambda g: g.priority)  # min keeps the earliest of equal priority
        _QUEUE.remove(nxt)
        nxt._queued = False
        if nxt._spawn():
            _RUNNING[0] = nxt
            return


def abandon() -> None:
    """Stop the running compile child and drop the queued ones: an interrupted run exits at once (the cache
    stays cold, and a later run compiles again)."""
    with _QUEUE_LOCK:
        _QUEUE.clear()
        running = _RUNNING[0]
        proc = running._proc if running is not None else None
    if proc is not None and proc.poll() is None:
        proc.terminate()
        proc.wait()


def _drain() -> None:
    """At exit: wait for the running child, then run the queued ones, so that the cache is left warm."""
    with _QUEUE_LOCK:
        _STATE["defer"] = False
        running = _RUNNING[0]
        busy = bool(_QUEUE) or (
            running is not None and running._proc is not None and running._proc.poll() is None
        )
    if busy:
        # Without a word the process would seem to hang after its output.
        print(
            "taccs: compiling the numba kernels once for this machine (up to a minute; later runs start "
            "at once)",
            file=sys.stderr,
            flush=True,
        )
    while True:
        with _QUEUE_LOCK:
            _advance()
            running = _RUNNING[0]
            proc = running._proc if running is not None else None
        if proc is None or proc.poll() is not None:
            with _QUEUE_LOCK:
                if not _QUEUE:
                    return
            continue
        proc.wait()


def _compile_child(module: str, pairs: Sequence[str]) -> None:
    """The child's work: compile ``(function, signature)`` pairs of ``module`` (numba writes its cache)."""
    if hasattr(os, "nice"):
        os.nice(10)  # background work: the parent's planning comes first on a machine loaded by other work
    mod = importlib.import_module(module)
    for name, spec in zip(pairs[::2], pairs[1::2], strict=True):
        getattr(mod, name).compile(_signature_of(spec))


class LazyKernel:
    """One numba dispatcher, compiled on first use (in the background when numba's cache is cold).

    Args:
        module: dotted name of the module defining the ``@njit(cache=True)`` function (imported on first use,
            so that importing taccs does not import numba).
        function: the function's name in that module.
        label: what warnings call it (``"clearance"`` -> "compiled clearance kernel unavailable ...").
        signature: an explicit numba signature (a string such as ``"int64(float64[::1])"``), or ``None`` for
            that of the first call's arguments.
        process: compile a cold kernel in this child process (with an explicit signature only), not in a
            thread; if the child fails, or leaves nothing loadable in the cache, a thread compiles it.
    """

    def __init__(
        self,
        module: str,
        function: str,
        label: str,
        signature: str | None = None,
        process: CompileProcess | None = None,
    ) -> None:
        self.module = module
        self.function = function
        self.label = label
        self.signature = signature
        self.process = process if signature is not None else None
        self._waiting_for_process = False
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

        if self.signature is None:
            return tuple(numba.typeof(a) for a in args)
        return _signature_of(self.signature)

    def _from_process(self, block: bool = False) -> Callable | None:
        """After the child process: load the kernel from the cache it wrote (or, if it left none, compile it),
        in a thread unless ``block``: numba's compiler lock may be held by another compile thread (the
        clearance kernel's), and the caller must not wait for that."""
        with self._lock:
            if not self._waiting_for_process:
                return self._kernel
            self._waiting_for_process = False
            disp = self._dispatcher()
            if disp is None:
                return None
            if block:
                self._compile(disp, self._signature(()))
                return self._kernel
            self._start_thread(disp, self._signature(()))
            return None

    def _start_thread(self, disp, sig) -> None:  # noqa: ANN001
        thread = threading.Thread(
            target=self._compile, args=(disp, sig), name=f"taccs-jit-{self.label}", daemon=True
        )
        self._thread = thread
        thread.start()
        atexit.register(thread.join)

    def get(self, args: tuple = (), background: bool = True) -> Callable | None:
        """The compiled kernel, or ``None`` while it is not ready (or unavailable); never blocks on a compile.

        Args:
            args: arguments like those of the calls (only read when no explicit signature was given).
            background: on a cold cache, start the compile (else only load a cached kernel).
        """
        ready = self._kernel
        if self._waiting_for_process:
            return self._from_process() if self.process.finished() else None
        if ready is not None or self._failed or self._thread is not None or mode() == "numpy":
            return ready
        with self._lock:
            if self._kernel is not None or self._thread is not None or self._failed:
                return self._kernel
            disp = self._dispatcher()
            if disp is None:
                return None
            sig = self._signature(args)
            if mode() == "sync":
                self._compile(disp, sig)
                return self._kernel
            with _CompilerLockTry() as free:
                if free:
                    try:
                        cached = disp._cache.load_overload(sig, disp.targetctx) is not None
                    except Exception:  # an internal of numba changed: decide by compiling
                        cached = False
                    if cached:
                        self._compile(disp, sig)
                        return self._kernel
            if not background:
                return None
            # cold (or unknown, while another compile holds numba's lock): compile in the background
            if self.process is not None and self.process.start():
                self._waiting_for_process = True
                return None
            self._start_thread(disp, sig)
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
        if k is None and self._waiting_for_process:
            self.process.wait()
            k = self._from_process(block=True)
        thread = self._thread
        if k is None and thread is not None:
            thread.join()
        if self._kernel is None and not self._failed and mode() != "numpy":
            disp = self._dispatcher()
            if disp is not None:
                self._compile(disp, self._signature(args))
        return self._kernel


if __name__ == "__main__":  # the child of CompileProcess: python -m taccs._jit MODULE NAME SIG [NAME SIG ...]
    _compile_child(sys.argv[1], sys.argv[2:])
