"""Private: whether the compiled (numba) clearance kernel serves a call, and getting it compiled.

The mechanism (a child process compiling into numba's cache when it is cold, the numpy pipeline serving
meanwhile, ``TACCS_KERNELS=numpy|sync``) is :class:`taccs._jit.LazyKernel`, shared with the kinematics
kernels. The kernel ``taccs.collision._compiled.evaluate_batch`` has one explicit signature (below): the
child can compile it without seeing the arguments, and the compile starts when a
:class:`~taccs.collision.clearance.ClearanceModel` is built, before the first call needs it.
"""

from __future__ import annotations

from collections.abc import Callable

from taccs._jit import CompileProcess, LazyKernel

_MODULE = "taccs.collision._compiled"

_F, _I, _B = "float64", "intp", "boolean"
_F1, _F2, _F3 = "float64[::1]", "float64[:, ::1]", "float64[:, :, ::1]"
_I1, _I2, _B1 = "intp[::1]", "intp[:, ::1]", "boolean[::1]"

#: The types of ``evaluate_batch``'s arguments, in order: the configurations and the cap, the model's tables
#: (``ClearanceModel._tables``), then the outputs. ``tests/test_clearance_kernels.py`` checks them against
#: ``numba.typeof`` of real arguments.
ARG_TYPES = (
    ("q", _F2), ("cap", _F),
    ("W", _F3), ("W2", _F3), ("wxv", _F2), ("wwv", _F2),
    ("p_k", _I1), ("p_seg_a", _F2), ("p_seg_b", _F2), ("half_h", _F1), ("p_R0", _F3), ("p_o0", _F2),
    ("p_is_box", _B1), ("p_n_int", _I1), ("p_half", _F2), ("p_rad2", _F1),
    ("ap_p", _I1), ("ap_o", _I1), ("ap_radii", _F1),
    ("o_seg_a", _F2), ("o_seg_b", _F2), ("o_fstart", _I1), ("o_fcount", _I1), ("o_vstart", _I1),
    ("o_vcount", _I1), ("vertices", _F2),
    ("fn", _F2), ("fo", _F1), ("f_nv", _I1), ("f_verts", _F3), ("f_en", _F3), ("f_ec", _F2), ("f_enu", _F3),
    ("f_ecu", _F2), ("f_nbr", _I2),
    ("r_start", _I1), ("r_count", _I1), ("r_centre", _F2), ("r_normal", _F2), ("r_radius", _F1),
    ("r_is_disc", _B1), ("r_k", _I1),
    ("e_start", _I1), ("e_count", _I1), ("e_verts", _F3), ("e_k", _I1),
    ("dist", _F1), ("lower", _F1), ("part", _I1), ("obst", _I1), ("xr", _F2), ("yo", _F2),
)  # fmt: skip
SIGNATURE = "void(" + ", ".join(t for _, t in ARG_TYPES) + ")"
#: ``screen_batch``: the same arguments and ``decided`` (N,) bool.
SCREEN_SIGNATURE = "void(" + ", ".join([t for _, t in ARG_TYPES] + [_B1]) + ")"

#: On a cold cache the screen kernel compiles first (a child of its own, a few seconds: the configurations in
#: collision or far from everything, most of a planner's batches), then the full kernel (its child loads the
#: shared parts from the cache), then the IK kernels (priority 2).
_SCREEN = LazyKernel(
    _MODULE, "screen_batch", "clearance screen", SCREEN_SIGNATURE,
    CompileProcess(_MODULE, (("screen_batch", SCREEN_SIGNATURE),), priority=0),
)  # fmt: skip
_CLEARANCE = LazyKernel(
    _MODULE, "evaluate_batch", "clearance", SIGNATURE,
    CompileProcess(_MODULE, (("evaluate_batch", SIGNATURE),), priority=1),
)  # fmt: skip


def start() -> None:
    """Start getting the kernels: the full one from the cache if it is there, else both compiled in the
    background, the screen kernel first."""
    if _CLEARANCE.get(background=False) is None:
        _SCREEN.get()
        _CLEARANCE.get()


def kernel() -> Callable | None:
    """The compiled ``evaluate_batch``, or ``None`` while it is not ready (or unavailable); starts getting it
    (a cache load, or a compile in a child process) on the first call."""
    return _CLEARANCE.get()


def screen_kernel() -> Callable | None:
    """The compiled ``screen_batch``, or ``None`` while it is not ready (or unavailable)."""
    return _SCREEN.get()


def wait_compiled(args: tuple = ()) -> Callable | None:
    """The compiled kernel, compiling it now (or waiting for the background compile) if needed; ``args`` is
    ignored (kept for callers that pass example arguments)."""
    return _CLEARANCE.wait()
