"""The URDFs are Table A1 and docs/decisions.md, Kinematic reading, and are what the generator writes."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from taccs.description.urdf import URDF_FILES, generate_urdfs

REPO = Path(__file__).resolve().parents[1]
URDF_DIR = REPO / "taccs" / "data" / "urdf"  # shipped as package data; urdf/ links here
URDF = URDF_DIR / "taccs.urdf"
TOL_M = 1e-9

# docs/decisions.md, Kinematic reading: joint axis and a point on it at home, frame 1, mm.
AXES = {
    "arm1_joint1": ((0, 0, 1), (0, 0, 470)),
    "arm1_joint2": ((0, 1, 0), (0, 0, 1010)),
    "arm1_joint3": ((0, 1, 0), (0, 0, 2504)),
    "arm1_joint4": ((0, 0, 1), (0, 0, 2504)),
    "arm1_joint5": ((0, 1, 0), (0, 0, 3764)),
    "arm1_joint6": ((0, 0, 1), (0, 0, 3764)),
    "arm2_joint1": ((0, 0, 1), (0, 0, 4516)),
    "arm2_joint2": ((0, 1, 0), (0, 0, 4816)),
    "arm2_joint3": ((0, 1, 0), (0, 0, 5646)),
    "arm2_joint4": ((0, 0, 1), (0, 0, 5646)),
    "arm2_joint5": ((0, 1, 0), (0, 0, 6346)),
    "arm2_joint6": ((0, 0, 1), (0, 0, 6346)),
}

# docs/decisions.md, Collision geometry: the last joint that moves each part (None: fixed to the base).
MOVED_BY = {
    "R1": None,
    "R2": "arm1_joint1",
    "R3": "arm1_joint1",
    "R4": "arm1_joint2",
    "R5": "arm1_joint2",
    "R6": "arm1_joint2",
    "R7": "arm1_joint3",
    "R8": "arm1_joint3",
    "R9": "arm1_joint4",
    "R10": "arm1_joint5",
    "R11": "arm1_joint6",
    "R12": "arm1_joint6",
    "R13": "arm2_joint1",
    "R14": "arm2_joint1",
    "R15": "arm2_joint2",
    "R16": "arm2_joint2",
    "R17": "arm2_joint2",
    "R18": "arm2_joint3",
    "R19": "arm2_joint3",
    "R20": "arm2_joint4",
    "R21": "arm2_joint5",
    "R22": "arm2_joint6",
}


def _table_a1() -> dict[str, dict]:
    parts: dict[str, dict] = {}
    with open(REPO / "tests" / "data" / "table_a1_robot.csv") as handle:
        rows = [row for row in csv.reader(handle) if row and not row[0].startswith("#")]
    for name, _, x, y, z, radius in rows:
        entry = parts.setdefault(name, {"points": [], "radius": None})
        entry["points"].append(np.array([float(x), float(y), float(z)]) / 1000.0)
        if radius:
            entry["radius"] = float(radius) / 1000.0
    return parts


def _urdf_parts() -> dict[str, dict]:
    """Collision geometry of the URDF in frame 1 at home, read with yourdfpy (independently of Pinocchio)."""
    robot = yourdfpy.URDF.load(str(URDF), build_scene_graph=True, load_meshes=False)
    out = {}
    for link_name, link in robot.link_map.items():
        T_link = robot.get_transform(link_name, robot.base_link)
        for collision in link.collisions:
            T = T_link @ (collision.origin if collision.origin is not None else np.eye(4))
            geometry = collision.geometry
            if geometry.cylinder is not None:
                half = geometry.cylinder.length / 2 * T[:3, 2]
                out[collision.name] = {
                    "points": [T[:3, 3] - half, T[:3, 3] + half],
                    "radius": geometry.cylinder.radius,
                    "link": link_name,
                }
            else:
                size = np.asarray(geometry.box.size)
                corners = np.array(np.meshgrid([-0.5, 0.5], [-0.5, 0.5], [-0.5, 0.5])).reshape(3, -1).T
                points = (T[:3, :3] @ (corners * size).T).T + T[:3, 3]
                out[collision.name] = {"points": list(points), "radius": None, "link": link_name}
    return out


def test_checked_in_urdfs_are_generated() -> None:
    generated = generate_urdfs()
    assert set(generated) == set(URDF_FILES)
    for name, text in generated.items():
        assert (URDF_DIR / name).read_text() == text, f"urdf/{name} is stale: rerun the generator"


def test_collision_geometry_is_table_a1() -> None:
    table, urdf = _table_a1(), _urdf_parts()
    assert sorted(urdf) == sorted(table) == sorted(MOVED_BY)
    for name, expected in table.items():
        got = urdf[name]
        if expected["radius"] is None:
            assert got["radius"] is None, name
            # Box vertices as sets: match each table vertex to its nearest URDF vertex.
            got_points = np.array(got["points"])
            for point in expected["points"]:
                assert np.min(np.linalg.norm(got_points - point, axis=1)) < TOL_M, (name, point)
        else:
            assert abs(got["radius"] - expected["radius"]) < TOL_M, name
            a, b = expected["points"]
            p, q = got["points"]
            error = min(
                max(np.linalg.norm(p - a), np.linalg.norm(q - b)),
                max(np.linalg.norm(p - b), np.linalg.norm(q - a)),
            )
            assert error < TOL_M, (name, error)


def test_joint_axes_and_part_assignment_match_reading() -> None:
    model = pin.buildModelFromUrdf(str(URDF))
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    assert [model.names[i] for i in range(1, model.njoints)] == list(AXES)
    for joint_id in range(1, model.njoints):
        name = model.names[joint_id]
        axis, point = AXES[name]
        placement = data.oMi[joint_id]
        # URDF revolute joints in Pinocchio rotate about the joint frame's axis given in the file.
        motion = model.joints[joint_id].shortname()
        local_axis = {"JointModelRZ": (0, 0, 1), "JointModelRY": (0, 1, 0)}.get(motion)
        assert local_axis is not None, (name, motion)
        np.testing.assert_allclose(placement.rotation @ np.array(local_axis), axis, atol=TOL_M)
        offset = placement.translation - np.array(point) / 1000.0
        # The joint origin must lie on the axis through the docs/decisions.md point.
        assert np.linalg.norm(np.cross(offset, np.array(axis, dtype=float))) < TOL_M, name
    geometry = pin.buildGeomFromUrdf(model, str(URDF), pin.GeometryType.COLLISION)
    urdf = _urdf_parts()
    links = {obj.name.rsplit("_", 1)[0] for obj in geometry.geometryObjects}
    for part, joint in MOVED_BY.items():
        link = urdf[part]["link"]
        assert link in links
        frame = model.frames[model.getFrameId(link)]
        assert (model.names[frame.parentJoint] if frame.parentJoint else None) == joint, part


@pytest.mark.parametrize("name", ["arm1.urdf", "arm2.urdf", "docking_link.urdf"])
def test_parts_load_alone(name: str) -> None:
    model = pin.buildModelFromUrdf(str(URDF_DIR / name))
    assert model.nq == (0 if name == "docking_link.urdf" else 6)
    if name == "arm2.urdf":
        data = model.createData()
        pin.framesForwardKinematics(model, data, pin.neutral(model))
        frame3 = data.oMf[model.getFrameId("arm2_ee")].translation
        np.testing.assert_allclose(frame3, (0, 0, (6680.5 - 4366) / 1000), atol=TOL_M)
