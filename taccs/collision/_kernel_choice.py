"""Private: whether the compiled (numba) clearance kernel serves a call, and getting it compiled.

The mechanism (background compile on a cold numba cache, the numpy pipeline serving meanwhile,
``TACCS_KERNELS=numpy|sync``) is :class:`taccs._jit.LazyKernel`, shared with the kinematics kernels; the
clearance kernel ``taccs.collision._compiled.evaluate_batch`` is compiled for the types of the first call's
arguments.
"""

from __future__ import annotations

from collections.abc import Callable

from taccs._jit import LazyKernel

_CLEARANCE = LazyKernel("taccs.collision._compiled", "evaluate_batch", "clearance")


def kernel(args: tuple) -> Callable | None:
    """The compiled ``evaluate_batch`` for arguments like ``args``, or ``None`` while it is not ready."""
    return _CLEARANCE.get(args)


def wait_compiled(args: tuple) -> Callable | None:
    """The compiled kernel, compiling it now (or waiting for the background compile) if needed."""
    return _CLEARANCE.wait(args)
