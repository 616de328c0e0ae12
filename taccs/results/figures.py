"""Figures of Section 5 (Figs. 9-14): iteration curves, clearance and joint curves, feasible-space clouds.

Matplotlib is used with the Agg backend (files only, no display). Inputs are
:class:`~taccs.results.tables.RunRecord`
s or plain arrays; nothing here runs a planner.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from taccs.results.tables import _METHOD_LABEL, METHODS, RunRecord  # noqa: F401

__all__ = ["plot_clearance", "plot_iteration_curves", "plot_joint_curves", "plot_point_clouds"]


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_iteration_curves(
    curves: Mapping[str, Sequence[float]],
    path: str | Path,
    title: str = "",
    ylabel: str = "best objective value",
) -> Path:
    """Figs. 11/12: best objective value per iteration, one line per label; returns the PNG path.

    Args:
        curves: label -> best value at iterations 1..k (any lengths).
        path: the PNG to write.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for label, values in curves.items():
        y = np.asarray(values, dtype=float)
        ax.plot(np.arange(1, y.size + 1), y, label=label, lw=1.5)
    ax.set_xlabel("iteration")
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(alpha=0.3)
    if curves:
        ax.legend(fontsize=8)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _pair_runs(labels: Sequence[str]) -> list[tuple[int, int, str]]:
    """Runs of equal consecutive labels: (start index, end index exclusive, label)."""
    runs: list[tuple[int, int, str]] = []
    start = 0
    for i in range(1, len(labels) + 1):
        if i == len(labels) or labels[i] != labels[start]:
            runs.append((start, i, labels[start]))
            start = i
    return runs


def plot_clearance(
    curves: Mapping[str, tuple[ArrayLike, ArrayLike, Sequence[str]]],
    threshold: float,
    path: str | Path,
    title: str = "",
) -> Path:
    """Fig. 13: least robot-obstacle distance over motion time, with DI_thred and the closest pair's labels.

    Args:
        curves: label (method) -> (t (n,) [s], distance (n,) [m], pair labels (n,) such as ``"R2-O1"``), and
            optionally a fourth item, a lower bound of the distance (n,) [m], drawn dotted in the same colour.
        threshold: DI_thred [m], drawn as a horizontal line.
        path: the PNG to write.

    Distances are drawn in mm; each stretch of time with one closest pair is labelled once at its minimum.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.2, 4.2))
    for label, (t, d, pairs, *rest) in curves.items():
        t = np.asarray(t, dtype=float)
        d_mm = 1e3 * np.asarray(d, dtype=float)
        (line,) = ax.plot(t, d_mm, label=label, lw=1.5)
        if rest:
            lb = 1e3 * np.asarray(rest[0], dtype=float)
            ax.plot(t, lb, color=line.get_color(), ls=":", lw=1.0, label=f"{label}: lower bound")
        pairs = list(pairs)
        if pairs:
            for start, end, pair in _pair_runs(pairs):
                k = start + int(np.argmin(d_mm[start:end]))
                ax.annotate(pair, (t[k], d_mm[k]), fontsize=7, color=line.get_color(),
                            textcoords="offset points", xytext=(0, 6), ha="center")  # fmt: skip
    ax.axhline(1e3 * threshold, color="red", ls="--", lw=1.0, label=f"DI_thred = {1e3 * threshold:g} mm")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("shortest distance DI(t) (mm)")
    if title:
        ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_joint_curves(
    t: ArrayLike,
    q: ArrayLike,
    v: ArrayLike,
    a: ArrayLike,
    v_limit: float,
    a_limit: float,
    path: str | Path,
    title: str = "",
    joint_limits: tuple[float, float] | None = None,
) -> Path:
    """Fig. 14: joint angles, velocities and accelerations of the 12 joints over time, with the limits.

    Args:
        t: times, shape (n,) [s].
        q, v, a: shape (n, 12) [rad, rad/s, rad/s^2] (arm 1 J1-J6, then arm 2 J1-J6).
        v_limit, a_limit: |v| and |a| limits [rad/s, rad/s^2], drawn as dashed lines.
        joint_limits: (lower, upper) [rad] to draw on the angle plot, or None.
        path: the PNG to write.

    Curves are drawn in deg, deg/s, deg/s^2 (Table 4's units).
    """
    plt = _pyplot()
    t = np.asarray(t, dtype=float)
    fig, axes = plt.subplots(3, 1, figsize=(7.2, 8.0), sharex=True)
    data = (np.degrees(q), np.degrees(v), np.degrees(a))
    ylabels = ("angle (deg)", "velocity (deg/s)", "acceleration (deg/s^2)")
    limits = (
        None if joint_limits is None else tuple(math.degrees(x) for x in joint_limits),
        (-math.degrees(v_limit), math.degrees(v_limit)),
        (-math.degrees(a_limit), math.degrees(a_limit)),
    )
    for ax, y, ylabel, lim in zip(axes, data, ylabels, limits, strict=True):
        for j in range(y.shape[1]):
            arm, joint = divmod(j, 6)
            ax.plot(t, y[:, j], lw=1.0, ls="-" if arm == 0 else ":", label=f"A{arm + 1} J{joint + 1}")
        if lim is not None:
            for value in lim:
                ax.axhline(value, color="red", ls="--", lw=0.8)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=6, ncol=6, loc="upper center")
    axes[-1].set_xlabel("time t (s)")
    if title:
        axes[0].set_title(title)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _draw_box(ax: Any, lo: Sequence[float], hi: Sequence[float], color: str = "red", ls: str = "-") -> None:
    """The 12 edges of an axis-aligned box on a 3-D axis."""
    xs, ys, zs = zip(lo, hi, strict=True)
    for i in range(2):
        for j in range(2):
            ax.plot([xs[0], xs[1]], [ys[i], ys[i]], [zs[j], zs[j]], color=color, lw=1.2, ls=ls)
            ax.plot([xs[i], xs[i]], [ys[0], ys[1]], [zs[j], zs[j]], color=color, lw=1.2, ls=ls)
            ax.plot([xs[i], xs[i]], [ys[j], ys[j]], [zs[0], zs[1]], color=color, lw=1.2, ls=ls)


def plot_point_clouds(
    points: ArrayLike,
    box: ArrayLike,
    path: str | Path,
    labels: Sequence[str],
    title: str = "",
    max_points: int = 20000,
    paper_box: ArrayLike | None = None,
) -> Path:
    """Figs. 9/10: a 3-D scatter of valid samples with the selected box drawn in red.

    Args:
        points: shape (n, 3), in the units to plot (e.g. mm or deg).
        box: [min, max] per axis, shape (3, 2), same units.
        path: the PNG to write.
        labels: the three axis labels.
        max_points: plot at most this many points (an evenly strided subset) to keep the file small.
        paper_box: optionally the paper's box, shape (3, 2), drawn dashed in green for comparison.
    """
    plt = _pyplot()
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    if pts.shape[0] > max_points:
        pts = pts[:: int(math.ceil(pts.shape[0] / max_points))]
    box = np.asarray(box, dtype=float)
    fig = plt.figure(figsize=(6.0, 5.4))
    ax = fig.add_subplot(projection="3d")
    ax.scatter(
        pts[:, 0], pts[:, 1], pts[:, 2], s=2.0, alpha=0.6, c=pts[:, 2], cmap="viridis", depthshade=False
    )
    _draw_box(ax, box[:, 0], box[:, 1], color="red")
    if paper_box is not None:
        pb = np.asarray(paper_box, dtype=float)
        _draw_box(ax, pb[:, 0], pb[:, 1], color="green", ls="--")
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.set_zlabel(labels[2])
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
