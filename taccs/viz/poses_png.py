"""Static pictures of a motion without a browser: a row of 3-D poses (like the paper's Fig. 15), as PNG.

The robot is drawn from the same URDF collision primitives (cylinders, boxes) as the meshcat scene, with
the capsule, the obstacles and the target frame. Matplotlib's object API is used (no pyplot), so this works
headless and leaves no global state.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from taccs.viz.robot_model import RobotDrawing, frame_z_along

#: Facets around a drawn cylinder.
_N_SIDES = 16
#: Part of the capsule drawn (x range [m]); the hull is 9 m long, the workspace about 5 m.
CAPSULE_X_RANGE = (-1.0, 4.5)
#: Axis limits of every panel [m], frame 1 (equal aspect).
VIEW_LIMITS = ((-1.0, 4.5), (-2.75, 2.75), (0.0, 7.0))
_OBSTACLE_RGBA = (0.55, 0.35, 0.25, 0.8)
_CAPSULE_RGBA = (0.6, 0.65, 0.7, 0.25)


def _cylinder_faces(T: np.ndarray, radius: float, length: float) -> list[np.ndarray]:
    """Side quads and two end polygons of a cylinder along the local z of T (centred), in frame 1."""
    a = 2 * np.pi * np.arange(_N_SIDES) / _N_SIDES
    ring = np.column_stack([radius * np.cos(a), radius * np.sin(a)])
    lo = np.column_stack([ring, np.full(_N_SIDES, -length / 2)]) @ T[:3, :3].T + T[:3, 3]
    hi = np.column_stack([ring, np.full(_N_SIDES, length / 2)]) @ T[:3, :3].T + T[:3, 3]
    nxt = np.roll(np.arange(_N_SIDES), -1)
    sides = [np.array([lo[i], lo[j], hi[j], hi[i]]) for i, j in zip(range(_N_SIDES), nxt, strict=True)]
    return [*sides, lo, hi]


def _box_faces(T: np.ndarray, size: Sequence[float]) -> list[np.ndarray]:
    h = 0.5 * np.asarray(size, dtype=float)
    c = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
    c = c @ T[:3, :3].T + T[:3, 3]
    loops = ((0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5))
    return [c[list(loop)] for loop in loops]


def _obstacle_faces(obs: Any) -> list[np.ndarray]:
    if hasattr(obs, "faces"):
        v = np.asarray(obs.vertices, dtype=float)
        return [v[np.asarray(f)] for f in obs.faces]
    p1, p2 = np.asarray(obs.p1, float), np.asarray(obs.p2, float)
    if obs.name == "capsule":  # draw only the stretch under the workspace
        axis = (p2 - p1) / np.linalg.norm(p2 - p1)
        lo, hi = CAPSULE_X_RANGE
        if abs(axis[0]) > 0.99:
            p1, p2 = p1 + axis * (lo - p1[0]) / axis[0], p1 + axis * (hi - p1[0]) / axis[0]
    return _cylinder_faces(frame_z_along(p1, p2), float(obs.radius), float(np.linalg.norm(p2 - p1)))


def _draw_triad(ax: Any, T: np.ndarray, length: float = 0.4) -> None:
    for k, colour in enumerate(("tab:red", "tab:green", "tab:blue")):
        end = T[:3, 3] + length * T[:3, k]
        ax.plot(*np.column_stack([T[:3, 3], end]), color=colour, linewidth=1.5)


def plot_poses(
    case: Any,
    q: np.ndarray,
    out: str | Path | None = None,
    *,
    titles: Sequence[str] | None = None,
    overlay: bool = False,
    robot: RobotDrawing | None = None,
    dpi: int = 110,
    view: tuple[float, float] = (22.0, -70.0),
) -> Any:
    """Draw configurations of the robot in the case's scene, in a row of panels or overlaid in one.

    Args:
        case: the ``Case`` (obstacles, capsule, target, ``robot_path``).
        q: joint angles, shape (n, 12) [rad].
        out: PNG to write (``None``: only return the figure).
        titles: one title per pose (row layout), e.g. ``"t = 1.20 s"``.
        overlay: draw every pose in one panel, later poses more opaque.
        robot: the robot drawing (default: from ``case.robot_path``).
        dpi: PNG resolution.
        view: matplotlib (elevation, azimuth) [deg].

    Returns:
        The ``matplotlib.figure.Figure``.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    robot = robot or RobotDrawing(case.robot_path)
    q = np.atleast_2d(np.asarray(q, dtype=float))
    parts_T, frames_T = robot.placements(q)
    n = q.shape[0]
    n_panels = 1 if overlay else n
    fig = Figure(figsize=(3.6 * n_panels + 0.4, 4.2), dpi=dpi)
    FigureCanvasAgg(fig)
    scene = [
        (f, _CAPSULE_RGBA if o.name == "capsule" else _OBSTACLE_RGBA)
        for o in (*case.obstacles, case.capsule)
        for f in _obstacle_faces(o)
    ]
    axes = [fig.add_subplot(1, n_panels, k + 1, projection="3d") for k in range(n_panels)]
    for ax in axes:
        faces, colours = zip(*scene, strict=True)
        # The panels have fixed limits (VIEW_LIMITS); autoscaling to the data only costs time and, on a fresh
        # 3-D axes, can overflow to non-finite limits.
        ax.add_collection3d(
            Poly3DCollection(list(faces), facecolors=list(colours), edgecolors="none"), autolim=False
        )
        _draw_triad(ax, np.asarray(case.target, float))
        ax.set_xlim(*VIEW_LIMITS[0])
        ax.set_ylim(*VIEW_LIMITS[1])
        ax.set_zlim(*VIEW_LIMITS[2])
        ax.set_box_aspect([hi - lo for lo, hi in VIEW_LIMITS])
        ax.view_init(elev=view[0], azim=view[1])
        ax.set_xlabel("x [m]", fontsize=7)
        ax.set_ylabel("y [m]", fontsize=7)
        ax.set_zlabel("z [m]", fontsize=7)
        ax.tick_params(labelsize=6)
    for i in range(n):
        ax = axes[0 if overlay else i]
        alpha = 0.25 + 0.75 * (i + 1) / n if overlay else 1.0
        faces, colours = [], []
        for j, part in enumerate(robot.parts):
            T = parts_T[i, j]
            fs = _cylinder_faces(T, *part.size) if part.kind == "cylinder" else _box_faces(T, part.size)
            faces += fs
            colours += [(*part.rgba[:3], alpha)] * len(fs)
        ax.add_collection3d(
            Poly3DCollection(faces, facecolors=colours, edgecolors=(0, 0, 0, 0.15 * alpha), linewidths=0.2),
            autolim=False,
        )
        _draw_triad(ax, frames_T[i, 0], 0.3)
        _draw_triad(ax, frames_T[i, 1], 0.3)
        if titles is not None and not overlay:
            ax.set_title(titles[i], fontsize=9)
    if overlay and titles is not None:
        axes[0].set_title(", ".join(titles), fontsize=8)
    fig.tight_layout()
    if out is not None:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out)
    return fig


def plan_poses_png(
    plan_or_path: Any,
    out: str | Path,
    *,
    n_poses: int = 5,
    overlay: bool = False,
    case: Any = None,
    urdf: str | Path | None = None,
) -> Path:
    """A PNG of ``n_poses`` configurations of a plan's motion, equally spaced in time over [0, T_A1 + T_A2].

    The plan is read and checked against its robot and case as in :func:`taccs.viz.playback.replay`.

    Returns:
        The PNG path.

    Raises:
        ViewerError: as for :func:`~taccs.viz.playback.replay`.
    """
    from taccs.viz.playback import _plan_context, plan_motion, read_plan

    if n_poses < 1:
        raise ValueError(f"n_poses must be >= 1, got {n_poses}")
    plan = read_plan(plan_or_path)
    robot, case = _plan_context(plan, case, urdf)
    total = plan["T_A1"] + plan["T_A2"]
    t_all, q_all = plan_motion(plan, fps=max(50.0, 4 * n_poses / max(total, 1e-9)))
    t_pick = np.linspace(0.0, total, n_poses)
    idx = np.abs(t_all[None, :] - t_pick[:, None]).argmin(axis=1)
    titles = [f"t = {t_all[k]:.2f} s" for k in idx]
    plot_poses(case, q_all[idx], out, titles=titles, overlay=overlay, robot=robot)
    return Path(out)
