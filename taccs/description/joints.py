"""The 12 joints of the TACCS in the order every array of this project uses: arm 1 J1-J6, then arm 2 J1-J6.

Index a configuration ``q`` of shape (..., 12) with these slices instead of bare ``[:6]`` / ``[6:]``::

    q[..., ARM1]   # arm 1's six joints (they move frame 2, the base of arm 2)
    q[..., ARM2]   # arm 2's six joints (they move frame 3, the task frame, relative to frame 2)
"""

from __future__ import annotations

__all__ = ["ARMS", "ARM1", "ARM2", "N_ARM_JOINTS", "N_JOINTS"]

#: Joints of one arm.
N_ARM_JOINTS = 6
#: Joints of the whole system.
N_JOINTS = 2 * N_ARM_JOINTS
#: Arm 1's joints in a 12-joint configuration.
ARM1 = slice(0, N_ARM_JOINTS)
#: Arm 2's joints in a 12-joint configuration.
ARM2 = slice(N_ARM_JOINTS, N_JOINTS)
#: Both, in the order the arms move (Section 4: arm 1 first).
ARMS = (ARM1, ARM2)
