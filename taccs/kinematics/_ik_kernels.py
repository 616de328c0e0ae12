"""Private: the compiled IK entry points (:mod:`taccs.kinematics._compiled_ik`), each compiled lazily.

Each is a :class:`taccs._jit.LazyKernel` with an explicit signature: ``.get()`` is the compiled function or
``None`` while numba compiles it in the background (cold cache) or when it is unavailable; the callers then
use the reference (the scalar code of :mod:`taccs.kinematics._scalar_ik` for one pose, the numpy code of
:func:`taccs.kinematics.ik.ik_batch` for a batch). Importing this module does not import numba.
"""

from __future__ import annotations

from taccs._jit import CompileProcess, LazyKernel

_MODULE = "taccs.kinematics._compiled_ik"

_SIGNATURES = {
    "arm_pose": "int64(float64[:, ::1], float64[::1], float64[:, ::1])",
    "arm_batch": "int64(float64[:, :, ::1], float64[::1], float64[:, :, ::1], boolean[:, ::1], boolean)",
    "robot_pose": "int64(float64[:, ::1], float64[:, ::1], float64[::1], float64[::1], float64[:, ::1])",
    "robot_batch": (
        "int64(float64[:, :, ::1], float64[:, :, ::1], float64[::1], float64[::1], "
        "float64[:, :, ::1], boolean[:, ::1], boolean)"
    ),
}

#: On a cold numba cache the four kernels compile together in one child process (about 5 s of CPU on
#: another core), not in a thread that would hold this process's GIL for that long while the planning runs;
#: after the clearance kernels' children (priorities 0, 1): the references serve the planner's IK almost as
#: fast.
_PROCESS = CompileProcess(_MODULE, tuple(_SIGNATURES.items()), priority=2)

#: One arm, one pose: (T (4, 4), P, out (8, 6)) -> k solutions in out[:k], or -1 for a bad pose. The
#: results go into an array the caller made: numba's boxing of a returned array costs more than the rest.
ARM_POSE = LazyKernel(_MODULE, "arm_pose", "arm IK", _SIGNATURES["arm_pose"], _PROCESS)

#: One arm, N poses: (T (N, 4, 4), P, q (N, 8, 6), valid (N, 8), check) -> first bad pose or -1.
ARM_BATCH = LazyKernel(_MODULE, "arm_batch", "batched arm IK", _SIGNATURES["arm_batch"], _PROCESS)

#: Both arms, one pose pair: (T2 (4, 4), T3 (4, 4), P1, P2, out (64, 12)) -> k in out[:k], or -1 / -2.
ROBOT_POSE = LazyKernel(_MODULE, "robot_pose", "TACCS IK", _SIGNATURES["robot_pose"], _PROCESS)

#: Both arms, N poses: (T2 (N, 4, 4), T3 (1 or N, 4, 4), P1, P2, q (N, 64, 12), valid (N, 64), check).
ROBOT_BATCH = LazyKernel(_MODULE, "robot_batch", "batched TACCS IK", _SIGNATURES["robot_batch"], _PROCESS)

ALL = (ARM_POSE, ARM_BATCH, ROBOT_POSE, ROBOT_BATCH)


def wait_all() -> bool:
    """Compile (or load) every IK kernel now; whether all are available (tests and benchmarks)."""
    return all(k.wait() is not None for k in ALL)
