"""Tests of taccs.viz without a browser: plan reading and sampling, scene contents, offline HTML, errors, PNG.

Oracles: taccs.trajectory.quintic (the motion), the paper's frame heights (Table A1), closed-form distances
(Coal against a box placed at a known gap), and the scene decoded back from the written HTML.
"""

from __future__ import annotations

import base64
import dataclasses
import json
import re
import socket
from pathlib import Path

import numpy as np
import pytest

from taccs.errors import ViewerError

REPO = Path(__file__).resolve().parents[1]
CASE1 = REPO / "configs" / "case1.yaml"
URDF = REPO / "urdf" / "taccs.urdf"
#: Sampling matches the trajectory module to rounding.
Q_TOL = 1e-12
#: Frame heights of Table A1 are exact to the URDF's 0.1 mm; FK adds rounding only.
FRAME_TOL = 1e-9
#: Coal's GJK distance between a cylinder and a convex hull: a few micrometres.
COAL_TOL = 1e-5
#: http(s) URLs the inlined meshcat/three.js code may contain without needing them (XML namespace names).
ALLOWED_URLS = ("http://www.w3.org/",)


def fixture_plan(**overrides) -> dict:
    """A made-up plan with the taccs.plan/1 fields the viewer reads (not a planner result)."""
    from taccs.viz.robot_model import file_sha256

    q0 = np.zeros(12)
    q1 = np.deg2rad([20, 40, 60, 0, 60, 0, 30, 20, 30, 0, 30, 0])
    plan = {
        "format": "taccs.plan/1",
        "robot": {"name": "taccs", "urdf": str(URDF), "sha256": file_sha256(URDF)},
        "case": {"name": "case1", "path": str(CASE1), "sha256": file_sha256(CASE1)},
        "method": "fixture",
        "seed": 0,
        "q_start": q0.tolist(),
        "q_target": q1.tolist(),
        "T_A1": 1.5,
        "T_A2": 1.0,
        "min_clearance": 0.1,
        "min_clearance_pair": ["R22", "O5"],
        "settings": {},
        "versions": {},
    }
    plan.update(overrides)
    return plan


@pytest.fixture(scope="module")
def case1():
    from taccs.case import load_case

    return load_case(CASE1, load_robot=False)


@pytest.fixture(scope="module")
def robot():
    from taccs.viz.robot_model import RobotDrawing

    return RobotDrawing(URDF)


@pytest.fixture()
def plan_file(tmp_path):
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(fixture_plan()))
    return path


def _commands(html: str) -> list[dict]:
    """The meshcat commands embedded in a written HTML file, decoded."""
    import umsgpack

    blobs = re.findall(r'_taccsB64\("([A-Za-z0-9+/=]+)"\)', html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


# ---------------------------------------------------------------------------------------------------------
# Plan reading and the motion
# ---------------------------------------------------------------------------------------------------------
def test_plan_motion_matches_trajectory_module():
    from taccs.trajectory.quintic import quintic_position
    from taccs.viz.playback import plan_motion, read_plan

    plan = read_plan(fixture_plan())
    t, q = plan_motion(plan, fps=20.0)
    qs, qt = plan["q_start"], plan["q_target"]
    # Eq. 9 per arm, sequenced by hand: arm 1 over [0, T_A1], then arm 2.
    t1 = plan["T_A1"]
    oracle = np.hstack(
        [quintic_position(qs[:6], qt[:6], t1, t), quintic_position(qs[6:], qt[6:], plan["T_A2"], t - t1)]
    )
    np.testing.assert_allclose(q, oracle, atol=Q_TOL)
    assert t[0] == 0.0 and t[-1] == pytest.approx(2.5) and np.any(t == plan["T_A1"])
    np.testing.assert_allclose(q[0], qs, atol=Q_TOL)
    np.testing.assert_allclose(q[-1], qt, atol=Q_TOL)
    assert np.all(np.diff(t) > 0)


def test_plan_motion_arms_never_move_together():
    from taccs.viz.playback import plan_motion, read_plan

    plan = read_plan(fixture_plan())
    t, q = plan_motion(plan, fps=50.0)
    phase1 = t <= plan["T_A1"]
    np.testing.assert_array_equal(q[phase1, 6:], np.broadcast_to(plan["q_start"][6:], (phase1.sum(), 6)))
    np.testing.assert_allclose(q[~phase1, :6], np.broadcast_to(plan["q_target"][:6], ((~phase1).sum(), 6)))


def test_read_plan_accepts_object_with_to_dict(plan_file):
    from taccs.viz.playback import read_plan

    class PlanLike:
        def to_dict(self):
            return fixture_plan(T_A1=2.0)

    assert read_plan(PlanLike())["T_A1"] == 2.0
    assert read_plan(plan_file)["_source"] == f"plan file {plan_file}"


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"format": "other/1"}, "format"),
        ({"q_target": [0.0] * 11}, "q_target"),
        ({"T_A2": -1.0}, "T_A2"),
        ({"T_A1": "fast"}, "T_A1"),
        ({"robot": "taccs"}, "robot"),
    ],
)
def test_read_plan_rejects_malformed_fields(change, match):
    from taccs.viz.playback import read_plan

    with pytest.raises(ViewerError, match=match):
        read_plan(fixture_plan(**change))


def test_read_plan_missing_field_and_missing_file(tmp_path):
    from taccs.viz.playback import read_plan

    plan = fixture_plan()
    del plan["q_start"]
    with pytest.raises(ViewerError, match="missing field.*q_start"):
        read_plan(plan)
    with pytest.raises(ViewerError, match="does not exist"):
        read_plan(tmp_path / "nope.json")
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(ViewerError, match="not valid JSON"):
        read_plan(tmp_path / "bad.json")


# ---------------------------------------------------------------------------------------------------------
# Plans of another robot or case
# ---------------------------------------------------------------------------------------------------------
def test_plan_of_another_robot_is_refused(tmp_path):
    from taccs.viz.playback import replay

    with pytest.raises(ViewerError, match="robot 'ur5'"):
        replay(fixture_plan(robot={"name": "ur5", "urdf": str(URDF)}), html=tmp_path / "a.html")
    with pytest.raises(ViewerError, match="another URDF"):
        replay(
            fixture_plan(robot={"name": "taccs", "urdf": str(URDF), "sha256": "0" * 64}),
            html=tmp_path / "b.html",
        )


def test_plan_of_another_case_is_refused(tmp_path):
    from taccs.viz.playback import replay

    with pytest.raises(ViewerError, match="is for case 'case1', not for case 'case2'"):
        replay(fixture_plan(), html=tmp_path / "a.html", case=REPO / "configs" / "case2.yaml")
    edited = tmp_path / "case1.yaml"
    edited.write_text(CASE1.read_text() + "\n# edited\n")
    with pytest.raises(ViewerError, match="another version of case 'case1'"):
        replay(fixture_plan(), html=tmp_path / "b.html", case=edited)
    with pytest.raises(ViewerError, match="case file .* does not exist"):
        replay(fixture_plan(), html=tmp_path / "c.html", case=tmp_path / "missing.yaml")


def test_no_meshcat_server_at_zmq_url(monkeypatch, plan_file):
    from taccs.viz import viewer
    from taccs.viz.playback import replay

    monkeypatch.setattr(viewer, "ZMQ_PROBE_TIMEOUT_S", 0.3)
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(ViewerError, match=r"no meshcat server answers .*meshcat-server"):
        replay(plan_file, zmq_url=f"tcp://127.0.0.1:{port}")


def test_nothing_to_show_on(plan_file):
    from taccs.viz.playback import replay

    with pytest.raises(ViewerError, match="nothing to show on"):
        replay(plan_file, open_server=False)


# ---------------------------------------------------------------------------------------------------------
# Robot drawing and distances
# ---------------------------------------------------------------------------------------------------------
def test_robot_parts_and_home_frames(robot):
    assert [p.name for p in robot.parts] == [f"R{i}" for i in range(1, 23)]
    assert {p.kind for p in robot.parts} == {"cylinder", "box"}
    _, frames = robot.placements(np.zeros(12))
    # Table A1: frame 2 at (0, 0, 4366) mm and frame 3 at (0, 0, 6680.5) mm, both with frame 1's orientation.
    expected = np.eye(4)
    expected[2, 3] = 4.366
    np.testing.assert_allclose(frames[0, 0], expected, atol=FRAME_TOL)
    np.testing.assert_allclose(frames[0, 1, :3, 3], [0, 0, 6.6805], atol=FRAME_TOL)


def test_closest_pair_against_a_box_at_a_known_gap(robot, case1):
    from taccs.obstacles import BoxObstacle
    from taccs.viz.clearance_view import closest_pairs

    gap = 0.1  # above R22's top disc (z = 6.6805 m at home); the capsule and O1-O8 are farther
    z0 = 6.6805 + gap
    v = np.array(
        [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0], [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]]
    )
    box = BoxObstacle("lid", v * [0.5, 0.5, 0.2] + [0, 0, z0])
    case = dataclasses.replace(case1, obstacles=(box,))
    res = closest_pairs(robot, case, np.zeros((1, 12)))
    assert res.part == ("R22",) and res.obstacle == ("lid",)
    assert res.distance[0] == pytest.approx(gap, abs=COAL_TOL)
    assert np.linalg.norm(res.p_obstacle[0] - res.p_robot[0]) == pytest.approx(gap, abs=COAL_TOL)
    assert res.p_obstacle[0, 2] == pytest.approx(z0, abs=COAL_TOL)


def test_clearance_colour_scale():
    from taccs.viz.scene import clearance_rgb

    thr = 0.05
    rgb = clearance_rgb(np.array([0.0, thr, 1.5 * thr, 2 * thr, 1.0]), thr)
    assert rgb[0, 0] > 0.8 and rgb[0, 1] < 0.1  # red below
    np.testing.assert_array_equal(rgb[1], rgb[0])  # red at the threshold
    assert rgb[2, 0] > 0.9 and 0.5 < rgb[2, 1] < 0.8  # amber in between
    np.testing.assert_array_equal(rgb[3], rgb[4])  # green from twice the threshold
    assert rgb[3, 1] > 0.7 and rgb[3, 0] < 0.1


def test_envelope_prism_error_within_epsilon(case1):
    from taccs.viz.scene import envelope_edges

    for obs in case1.obstacles:
        if hasattr(obs, "faces"):
            continue
        pts = envelope_edges(obs, case1.epsilon).reshape(-1, 3)
        axis = (obs.p2 - obs.p1) / np.linalg.norm(obs.p2 - obs.p1)
        radial = np.linalg.norm(np.cross(pts - obs.p1, axis), axis=1)
        # Vertices of the circumscribed prism: outside the cylinder by at most epsilon (Section 3).
        assert np.all(radial >= obs.radius - 1e-12) and np.all(radial <= obs.radius + case1.epsilon + 1e-12)


# ---------------------------------------------------------------------------------------------------------
# Offline HTML and the live server
# ---------------------------------------------------------------------------------------------------------
def test_replay_html_is_self_contained_and_holds_the_animation(tmp_path, plan_file, case1):
    from taccs.viz.playback import replay

    out = replay(plan_file, html=tmp_path / "replay.html", fps=10.0)
    html = Path(out).read_text()
    urls = set(re.findall(r"https?://[^\s\"'<>)\\]+", html))
    assert all(u.startswith(ALLOWED_URLS) for u in urls), urls
    assert not re.search(r"<(script|link|img)[^>]+(src|href)=", html)
    cmds = _commands(html)
    paths = {c["path"] for c in cmds}
    for name in [o.name for o in case1.obstacles]:
        assert f"/meshcat/taccs/obstacles/{name}" in paths
        assert f"/meshcat/taccs/envelope/obstacles/{name}" in paths
    assert "/meshcat/taccs/capsule" in paths
    assert any(p.startswith("/meshcat/taccs/envelope/robot_slices/R5") for p in paths)
    hidden = [c for c in cmds if c["type"] == "set_property" and c["path"] == "/meshcat/taccs/envelope"]
    assert hidden and hidden[0]["value"] is False
    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    assert "/meshcat/taccs/robot/R22" in clips and "/meshcat/taccs/frames/frame2" in clips
    assert "/meshcat/taccs/clearance/line/<object>" in clips  # the colour track
    clip = clips["/meshcat/taccs/robot/R22"]
    times = [k["time"] / clip["fps"] for k in clip["tracks"][0]["keys"]]
    assert times[0] == 0.0 and times[-1] == pytest.approx(2.5)  # real time: T_A1 + T_A2


def test_target_triad_at_case_target(tmp_path, case1):
    from taccs.viz.playback import show

    html = Path(show(CASE1, html=tmp_path / "show.html")).read_text()
    cmds = _commands(html)
    assert not [c for c in cmds if c["type"] == "set_animation"]
    (tgt,) = [c for c in cmds if c["type"] == "set_transform" and c["path"] == "/meshcat/taccs/frames/target"]
    np.testing.assert_allclose(np.reshape(tgt["matrix"], (4, 4)).T, case1.target, atol=1e-6)  # column-major
    (root,) = [c for c in cmds if c["type"] == "set_transform" and c["path"] == "/meshcat/taccs"]
    centre = -np.reshape(root["matrix"], (4, 4)).T[:3, 3]  # the orbit centre: inside the scene's box
    assert 0.0 < centre[0] < 3.5 and abs(centre[1]) < 1.0 and 0.5 < centre[2] < 6.7


def test_show_rejects_bad_q(tmp_path):
    from taccs.viz.playback import show

    with pytest.raises(ViewerError, match="12 finite joint angles"):
        show(CASE1, q=np.zeros(6), html=tmp_path / "x.html")


def test_live_server_replay_and_cleanup(plan_file):
    from taccs.viz.playback import replay
    from taccs.viz.scene import open_viewer

    with open_viewer() as viewer:
        proc = viewer._proc
        url = replay(plan_file, viewer=viewer, fps=5.0)
        assert url.startswith("http://127.0.0.1:")
        scene_html = viewer.vis.static_html()  # the server's own scene dump
        assert "MeshCat.Viewer" in scene_html and len(scene_html) > 500_000
        # The zmq URL of this server answers the probe.
        from taccs.viz.viewer import _probe

        _probe(viewer.vis.window.zmq_url)
    assert proc.poll() is not None  # the server process is gone


# ---------------------------------------------------------------------------------------------------------
# Static PNG
# ---------------------------------------------------------------------------------------------------------
def test_poses_png_draws_the_robot(tmp_path, plan_file):
    import matplotlib.image as mpimg

    from taccs.viz.poses_png import plan_poses_png

    out = plan_poses_png(plan_file, tmp_path / "poses.png", n_poses=3)
    img = mpimg.imread(out)[..., :3]
    assert img.shape[1] > 2 * img.shape[0]  # a row of panels
    orange = np.all(np.abs(img - np.array([0.90, 0.60, 0.15])) < 0.12, axis=-1)  # the docking box R12
    assert orange.sum() > 30
    overlay = plan_poses_png(plan_file, tmp_path / "overlay.png", n_poses=3, overlay=True)
    assert mpimg.imread(overlay).shape[1] < img.shape[1]


def test_package_exports_are_functions():
    import taccs.viz
    import taccs.viz.playback  # noqa: F401 - importing the submodule must not shadow the function names
    from taccs.viz import plan_poses_png, replay, screenshot, show

    assert all(
        callable(f) and f.__name__ == n
        for f, n in (
            (replay, "replay"),
            (show, "show"),
            (plan_poses_png, "plan_poses_png"),
            (screenshot, "screenshot"),
        )
    )
    assert taccs.viz.replay is replay
