"""The meshcat scene of a TACCS case: robot, capsule, obstacles, envelopes, frames and the clearance line.

Scene tree (paths under ``/meshcat/taccs``; each can be hidden from meshcat's control panel)::

    robot/<R1..R22>              the URDF's collision primitives, coloured as in the URDF
    obstacles/<O..>              true obstacle shapes (polytopes, cylinders)
    capsule                      the hull (docs/decisions.md, The capsule), translucent
    envelope/obstacles/<O..>     circumscribed prisms (Section 3) and polytope edges, hidden at start
    envelope/capsule             the capsule's prism, hidden at start
    envelope/robot_slices/<R..>  circle slices of the robot cylinders (slice spacing), hidden at start
    frames/frame2, frames/frame3 triads of frame 2 (arm 1 end effector) and frame 3 (arm 2 end effector)
    frames/target                triad of the target pose of frame 3
    clearance/line               segment between the closest points of the minimum-distance pair,
                                 coloured by :func:`clearance_rgb`
    via_points/<k>               motions through via-points: a sphere at frame 3 (arm 2's end effector) at
                                 each via-point, frame 2's too while arm 1 moves (:func:`draw_via_points`)
    via_points/tool_path         the path frame 3 travels over the sampled motion

The viewers it draws into (a live meshcat server, or an in-memory recording written as one HTML file) are
:mod:`taccs.viz.viewer`'s, re-exported here. meshcat is imported lazily.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from taccs.viz.clearance_view import ClosestPair, closest_pairs
from taccs.viz.robot_model import RobotDrawing, frame_z_along
from taccs.viz.viewer import RecordingWindow as RecordingWindow
from taccs.viz.viewer import Viewer as Viewer
from taccs.viz.viewer import _meshcat
from taccs.viz.viewer import open_viewer as open_viewer
from taccs.viz.viewer import recording_viewer as recording_viewer

ROOT = "taccs"
#: Radius of the clearance segment and of the triad arms [m].
LINE_RADIUS = 0.012
TRIAD_LENGTH = 0.4
#: Points per robot circle slice and per drawn circle.
_CIRCLE_POINTS = 24
_OBSTACLE_RGBA = (0.55, 0.35, 0.25, 0.85)
_CAPSULE_RGBA = (0.6, 0.65, 0.7, 0.35)
_ENVELOPE_RGB = (0.1, 0.1, 0.1)
_SLICE_RGB = (0.95, 0.2, 0.6)
#: Camera: it looks along -CAMERA_DIRECTION (frame 1) at a point of the box holding the robot's sampled
#: poses, the target and the obstacles, from CAMERA_DISTANCE_FACTOR times the box's diagonal.
#: meshcat's orbit controls turn about the world origin, so the node ``/meshcat/taccs`` is frame 1 shifted
#: by minus that centre (see :func:`camera_for`).
CAMERA_DIRECTION = (0.3, -1.0, 0.45)
CAMERA_DISTANCE_FACTOR = 0.75
#: Where in the box the camera looks (fractions of x, y, z); low in z, where the obstacles and target are.
CAMERA_CENTRE_FRACTION = np.array([0.5, 0.5, 0.45])
#: Background gradient (top, bottom), RGB in [0, 1].
BACKGROUND = ((1.0, 1.0, 1.0), (0.82, 0.85, 0.9))


def clearance_rgb(distance: np.ndarray, threshold: float) -> np.ndarray:
    """Colour of the clearance segment: red at or below the threshold, amber at 1.5x, green from 2x up.

    Args:
        distance: shape (n,) [m].
        threshold: the clearance threshold DI_thred [m].

    Returns:
        RGB in [0, 1], shape (n, 3).
    """
    d = np.asarray(distance, dtype=float)
    if threshold > 0:
        u = np.clip((d - threshold) / threshold, 0.0, 1.0)  # 0 at the threshold, 1 at twice it
    else:
        u = (d > 0).astype(float)
    red, amber, green = np.array([0.9, 0.05, 0.05]), np.array([1.0, 0.65, 0.0]), np.array([0.05, 0.75, 0.1])
    lo = (u <= 0.5)[:, None]
    t = np.where(u <= 0.5, 2 * u, 2 * u - 1)[:, None]
    rgb = np.where(lo, red + t * (amber - red), amber + t * (green - amber))
    rgb[d <= threshold] = red
    return rgb


def _hex(rgb) -> int:
    r, g, b = (int(round(255 * float(c))) for c in rgb[:3])
    return (r << 16) | (g << 8) | b


def _material(rgba, mc):
    opacity = float(rgba[3]) if len(rgba) > 3 else 1.0
    return mc.geometry.MeshLambertMaterial(color=_hex(rgba), opacity=opacity, transparent=opacity < 1.0)


# meshcat's cylinders run along their local y axis, URDF and obstacle ones along z: Rx(+90 deg) maps y to z.
_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])


def _segments(points: np.ndarray, closed: bool = True) -> np.ndarray:
    """Polyline (m, 3) -> LineSegments vertex pairs, shape (3, 2 m) (closed) float32."""
    nxt = np.roll(points, -1, axis=0) if closed else points[1:]
    start = points if closed else points[:-1]
    return np.stack([start, nxt], axis=1).reshape(-1, 3).T.astype(np.float32)


def _line_object(pairs: np.ndarray, rgb, mc):
    return mc.geometry.LineSegments(
        mc.geometry.PointsGeometry(pairs), mc.geometry.LineBasicMaterial(color=_hex(rgb))
    )


def _loop_edges(vertices: np.ndarray, faces: Any) -> np.ndarray:
    v = np.asarray(vertices, dtype=float)
    return np.concatenate([np.stack([v[f], v[np.roll(f, -1)]], axis=1) for f in faces])


def envelope_edges(obstacle: Any, epsilon: float) -> np.ndarray:
    """Edges of an obstacle's envelope (Section 3): a polytope's edges, or a cylinder's circumscribed prism.

    The prism is the planner's (``taccs.collision.scene.cylinder_polytope``): the fewest edges N_e whose
    envelope error r (1 / cos(pi / N_e) - 1) is at most epsilon.

    Args:
        obstacle: a ``BoxObstacle`` or a ``CylinderObstacle``.
        epsilon: largest envelope error [m].

    Returns:
        Segment end points, shape (n_segments, 2, 3) [m].
    """
    if hasattr(obstacle, "faces"):
        return _loop_edges(obstacle.vertices, obstacle.faces)
    from taccs.collision.scene import cylinder_polytope  # the planner's own prism, not a copy

    poly = cylinder_polytope(obstacle, epsilon)
    return _loop_edges(poly.vertices, poly.faces)


def _triangles(obstacle: Any) -> tuple[np.ndarray, np.ndarray]:
    faces = [np.asarray(f) for f in obstacle.faces]
    tris = [np.array([f[0], f[i], f[i + 1]]) for f in faces for i in range(1, len(f) - 1)]
    return np.asarray(obstacle.vertices, dtype=np.float32), np.asarray(tris, dtype=np.uint32)


@dataclass(frozen=True)
class SceneSamples:
    """Everything that moves, at the sample times of a replay (or one static pose).

    Attributes:
        t: sample times, shape (n,) [s].
        q: joint angles, shape (n, 12) [rad].
        parts: T_part_in_frame1, shape (n, n_parts, 4, 4).
        frames: T_frame2_in_frame1 and T_frame3_in_frame1, shape (n, 2, 4, 4).
        closest: the minimum-distance pair at each sample.
    """

    t: np.ndarray
    q: np.ndarray
    parts: np.ndarray
    frames: np.ndarray
    closest: ClosestPair


def sample_scene(robot: RobotDrawing, case: Any, t: np.ndarray, q: np.ndarray) -> SceneSamples:
    """Poses and closest points for joint angles ``q`` (n, 12) [rad] at times ``t`` (n,) [s]."""
    parts, frames = robot.placements(q)
    return SceneSamples(
        t=np.asarray(t, float),
        q=np.asarray(q, float),
        parts=parts,
        frames=frames,
        closest=closest_pairs(robot, case, q, parts),
    )


def _line_transform(p_robot: np.ndarray, p_obstacle: np.ndarray) -> tuple[np.ndarray, float]:
    """Pose and length of the unit clearance cylinder (meshcat y axis) from robot point to obstacle point."""
    d = p_obstacle - p_robot
    length = float(np.linalg.norm(d))
    if length < 1e-9:
        T = np.eye(4)
        T[:3, 3] = p_robot
        return T, 1e-4
    T = frame_z_along(p_robot, p_obstacle) @ _Y_TO_Z
    return T, length


def camera_for(samples: SceneSamples, case: Any) -> tuple[np.ndarray, np.ndarray]:
    """Orbit centre (3,) and camera offset from it (3,) [m], frame 1, framing the whole motion.

    The box holds every part origin at every sample, frames 2 and 3, the target and the obstacles (not the
    capsule, which is long).
    """
    pts = [
        samples.parts[:, :, :3, 3].reshape(-1, 3),
        samples.frames[:, :, :3, 3].reshape(-1, 3),
        np.asarray(case.target, float)[None, :3, 3],
    ]
    for obs in case.obstacles:
        pts.append(np.asarray(obs.vertices) if hasattr(obs, "faces") else np.stack([obs.p1, obs.p2]))
    p = np.concatenate(pts)
    lo, hi = p.min(axis=0), p.max(axis=0)
    d = np.asarray(CAMERA_DIRECTION, float)
    centre = lo + CAMERA_CENTRE_FRACTION * (hi - lo)
    return centre, d / np.linalg.norm(d) * CAMERA_DISTANCE_FACTOR * float(np.linalg.norm(hi - lo))


def build_scene(
    vis: Any, robot: RobotDrawing, case: Any, samples: SceneSamples, *, fps: float = 30.0, play: bool = True
) -> None:
    """Draw the whole scene into ``vis`` (see the module docstring for the paths).

    With one sample the scene is static; with more, their poses become a meshcat animation at real time
    (frame k at time ``samples.t[k]``), controlled from the panel's Animations folder.

    Args:
        vis: a ``meshcat.Visualizer`` (server or :func:`recording_viewer`).
        robot: the robot drawing.
        case: the ``taccs.case.Case`` (obstacles, capsule, target, clearance threshold, epsilon, spacing).
        samples: from :func:`sample_scene`.
        fps: frame rate the animation clip is stored with (key times are exact whatever it is).
        play: start playing when loaded.
    """
    mc = _meshcat()
    g = mc.geometry
    tf = mc.transformations
    root = vis[ROOT]
    root.delete()
    vis["/Background"].set_property("top_color", list(BACKGROUND[0]))
    vis["/Background"].set_property("bottom_color", list(BACKGROUND[1]))
    vis["/Grid"].set_property("visible", False)  # the capsule is the ground here
    vis["/Axes"].set_property("visible", False)  # frame 1 is the robot's base; frames/ has the triads
    centre, offset = camera_for(samples, case)
    root.set_transform(tf.translation_matrix(-centre))
    # The camera's parent "rotated" is y-up: frame-1 (x, y, z) is its (x, z, -y).
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", [float(offset[0]), float(offset[2]), float(-offset[1])]
    )

    # Robot parts and their slices.
    spacing = float(case.slice_spacing)
    for part in robot.parts:
        node = root["robot"][part.name]
        if part.kind == "cylinder":
            radius, length = part.size
            node["shape"].set_object(g.Cylinder(length, radius), _material(part.rgba, mc))
            node["shape"].set_transform(_Y_TO_Z)
            n_slices = max(2, math.ceil(length / spacing) + 1)
            a = 2 * np.pi * np.arange(_CIRCLE_POINTS) / _CIRCLE_POINTS
            rings = [
                np.column_stack([radius * np.cos(a), radius * np.sin(a), np.full(a.shape, z)])
                for z in np.linspace(-length / 2, length / 2, n_slices)
            ]
            pairs = np.concatenate([_segments(r) for r in rings], axis=1)
            root["envelope"]["robot_slices"][part.name].set_object(_line_object(pairs, _SLICE_RGB, mc))
        else:
            node["shape"].set_object(g.Box(list(part.size)), _material(part.rgba, mc))

    # Obstacles, capsule and their envelopes.
    for obs in (*case.obstacles, case.capsule):
        node = root["capsule"] if obs.name == "capsule" else root["obstacles"][obs.name]
        env = (
            root["envelope"]["capsule"] if obs.name == "capsule" else root["envelope"]["obstacles"][obs.name]
        )
        rgba = _CAPSULE_RGBA if obs.name == "capsule" else _OBSTACLE_RGBA
        if hasattr(obs, "faces"):
            verts, tris = _triangles(obs)
            node.set_object(g.TriangularMeshGeometry(verts, tris), _material(rgba, mc))
        else:
            p1, p2 = np.asarray(obs.p1, float), np.asarray(obs.p2, float)
            node.set_object(
                g.Cylinder(float(np.linalg.norm(p2 - p1)), float(obs.radius)), _material(rgba, mc)
            )
            node.set_transform(frame_z_along(p1, p2) @ _Y_TO_Z)
        edges = envelope_edges(obs, float(case.epsilon))
        env.set_object(_line_object(edges.reshape(-1, 3).T.astype(np.float32), _ENVELOPE_RGB, mc))
    root["envelope"].set_property("visible", False)

    # Frames: triads of frames 2, 3 and the target.
    for name in ("frame2", "frame3", "target"):
        _triad(root["frames"][name], mc)
    root["frames"]["target"].set_transform(np.asarray(case.target, float))

    # Clearance segment: a unit cylinder scaled to the closest-point distance.
    line = root["clearance"]["line"]
    line.set_object(g.Cylinder(1.0, LINE_RADIUS), g.MeshBasicMaterial(color=0x00C000))
    rgb = clearance_rgb(samples.closest.distance, float(case.clearance_threshold))

    def pose_all(target: Any, k: int, animated: bool) -> None:
        for j, part in enumerate(robot.parts):
            T = samples.parts[k, j]
            target[ROOT]["robot"][part.name].set_transform(T)
            if part.kind == "cylinder":
                target[ROOT]["envelope"]["robot_slices"][part.name].set_transform(T)
        target[ROOT]["frames"]["frame2"].set_transform(samples.frames[k, 0])
        target[ROOT]["frames"]["frame3"].set_transform(samples.frames[k, 1])
        T, length = _line_transform(samples.closest.p_robot[k], samples.closest.p_obstacle[k])
        ln = target[ROOT]["clearance"]["line"]
        ln.set_transform(T)
        if animated:
            ln.set_property("scale", "vector3", [1.0, length, 1.0])
            # meshcat-python puts an object at <path>/<object>; its material lives there, not on <path>.
            ln["<object>"].set_property("material.color", "color", [float(c) for c in rgb[k]])
        else:
            ln.set_transform(T @ np.diag([1.0, length, 1.0, 1.0]))
            ln.set_property("color", [float(c) for c in rgb[k]] + [1.0])

    n = len(samples.t)
    pose_all(vis, 0, animated=False)
    if n > 1:
        anim = mc.animation.Animation(default_framerate=fps)
        for k in range(n):
            with anim.at_frame(vis, float(samples.t[k] * fps)) as frame:
                pose_all(frame, k, animated=True)
        vis.set_animation(anim, play=play, repetitions=1)


#: Via-point markers: sphere radius [m] and colours (frame 3, frame 2, the tool path).
VIA_MARKER_RADIUS = 0.06
_VIA_RGB = (1.0, 0.55, 0.0)
_VIA_FRAME2_RGB = (0.2, 0.45, 1.0)
_TOOL_PATH_RGB = (1.0, 0.7, 0.2)


def draw_via_points(
    vis: Any, samples: SceneSamples, via_index: np.ndarray, arm1_moves: np.ndarray | None = None
) -> None:
    """Mark the via-points of a motion: spheres at frame 3's position at the samples ``via_index`` (k,) and,
    where ``arm1_moves`` (k,) is True (the via-point lies in arm 1's phase), at frame 2's position too; and
    the polyline frame 3 travels over all samples. Draws under ``via_points/`` (static: they do not move).
    """
    mc = _meshcat()
    node = vis[ROOT]["via_points"]
    node.delete()
    idx = np.asarray(via_index, dtype=int)
    arm1 = np.zeros(idx.size, bool) if arm1_moves is None else np.asarray(arm1_moves, bool)
    sphere = mc.geometry.Sphere(VIA_MARKER_RADIUS)
    move = mc.transformations.translation_matrix
    for j, k in enumerate(idx):
        node[f"{j}"]["frame3"].set_object(sphere, mc.geometry.MeshLambertMaterial(color=_hex(_VIA_RGB)))
        node[f"{j}"]["frame3"].set_transform(move(samples.frames[k, 1, :3, 3]))
        if arm1[j]:
            node[f"{j}"]["frame2"].set_object(
                sphere, mc.geometry.MeshLambertMaterial(color=_hex(_VIA_FRAME2_RGB))
            )
            node[f"{j}"]["frame2"].set_transform(move(samples.frames[k, 0, :3, 3]))
    path = samples.frames[:, 1, :3, 3]
    if len(path) > 1:
        node["tool_path"].set_object(_line_object(_segments(path, closed=False), _TOOL_PATH_RGB, mc))


def _triad(node: Any, mc: Any) -> None:
    """Three thin cylinders along x (red), y (green), z (blue) of the node's frame."""
    g = mc.geometry
    axes = {
        "x": (np.array([1.0, 0, 0]), 0xE02020),
        "y": (np.array([0, 1.0, 0]), 0x20B020),
        "z": (np.array([0, 0, 1.0]), 0x2040E0),
    }
    for name, (axis, colour) in axes.items():
        node[name].set_object(g.Cylinder(TRIAD_LENGTH, LINE_RADIUS), g.MeshBasicMaterial(color=colour))
        node[name].set_transform(frame_z_along(np.zeros(3), axis * TRIAD_LENGTH) @ _Y_TO_Z)
