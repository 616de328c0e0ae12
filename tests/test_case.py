"""Tests of the case files and their loader (taccs.case, taccs.obstacles).

Oracles: Table A1 / Table 4 numbers typed in again here (mm, deg), scipy's ConvexHull and Rotation,
closed-form volumes, and the broken files of tests/data/.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from taccs.case import load_case
from taccs.errors import CaseFileError, GeometryError
from taccs.obstacles import PLANARITY_TOL, BoxObstacle, CylinderObstacle

ROOT = Path(__file__).resolve().parents[1]
CASE1 = ROOT / "configs" / "case1.yaml"
CASE2 = ROOT / "configs" / "case2.yaml"
DATA = ROOT / "tests" / "data"

MM = 1e-3
DEG = math.pi / 180
#: Exact conversions of exact decimal numbers: only float rounding is allowed.
SI_TOL = 1e-12
#: Geometric identities on the loaded polytopes (m).
GEOM_TOL = 1e-9

# Table A1 spot checks, mm, 1-based vertex numbers.
TABLE_A1_VERTICES = {
    ("O1", 1): (850, 450, 500),
    ("O1", 7): (1150, 750, 1300),
    ("O2", 3): (2160, -340, 500),
    ("O2", 5): (1840, -660, 1500),
    ("O5", 6): (3150, -150, 850),
    ("O6", 4): (3580, 120, 700),
    ("O9", 3): (3150, 601.04, 388.91),
    ("O9", 8): (2850, 707.11, 494.97),
    ("O10", 5): (3580, 692.97, 862.67),
    ("O10", 7): (3820, 862.67, 692.97),  # corrected (docs/decisions.md, Obstacle 10's vertex)
    ("O10", 8): (3580, 862.67, 692.97),
}
TABLE_A1_CYLINDERS = {  # name: (p1, p2, radius), mm
    "O3": ((800, -500, 550), (800, -500, 1300), 200),
    "O4": ((1800, 500, 550), (1800, 500, 1500), 200),
    "O7": ((3000, -550, 550), (3000, -550, 1000), 150),
    "O8": ((3000, 550, 550), (3000, 550, 1000), 150),
    "O11": ((3000, 0, 777.82), (3000, 318.2, 1096.02), 150),
    "O12": ((3000, 777.82, 0), (3000, 1096.02, 318.2), 150),
}
# Table 4 bounds: dx, dy, dz mm; alpha, beta, gamma deg.
TABLE_4_BOUNDS = {
    "case1": [(1500, 3000), (-1000, 1000), (820, 2200), (-180, 180), (-90, 90), (-180, 180)],
    "case2": [(1500, 2800), (-200, 1800), (800, 1880), (-180, 180), (-90, 90), (-180, 180)],
}


@pytest.fixture(scope="module")
def cases():
    return {"case1": load_case(CASE1, load_robot=False), "case2": load_case(CASE2, load_robot=False)}


def _boxes(case):
    return [o for o in case.obstacles if isinstance(o, BoxObstacle)]


def _write(tmp_path: Path, data: dict, name: str = "case.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _case1_dict() -> dict:
    return yaml.safe_load(CASE1.read_text())


# ---------------------------------------------------------------- published numbers


def test_obstacles_per_case(cases):
    assert [o.name for o in cases["case1"].obstacles] == [f"O{i}" for i in range(1, 9)]
    assert [o.name for o in cases["case2"].obstacles] == ["O1", "O2", "O3", "O4", "O9", "O10", "O11", "O12"]
    assert cases["case1"].name == "case1" and cases["case2"].name == "case2"


def test_table_a1_vertices_in_si(cases):
    for (name, number), xyz_mm in TABLE_A1_VERTICES.items():
        case = cases["case1"] if name in ("O5", "O6") else cases["case2"]
        got = case.obstacle(name).vertices[number - 1]
        np.testing.assert_allclose(
            got, np.array(xyz_mm) * MM, rtol=0, atol=SI_TOL, err_msg=f"{name} v{number}"
        )


def test_table_a1_cylinders_in_si(cases):
    for name, (p1, p2, r) in TABLE_A1_CYLINDERS.items():
        case = cases["case1"] if name in ("O3", "O4", "O7", "O8") else cases["case2"]
        obs = case.obstacle(name)
        assert isinstance(obs, CylinderObstacle)
        np.testing.assert_allclose(obs.p1, np.array(p1) * MM, atol=SI_TOL)
        np.testing.assert_allclose(obs.p2, np.array(p2) * MM, atol=SI_TOL)
        assert obs.radius == pytest.approx(r * MM, abs=SI_TOL)
        assert obs.n_edges == 12


def test_shared_obstacles_identical(cases):
    for name in ("O1", "O2", "O3", "O4"):
        a, b = cases["case1"].obstacle(name), cases["case2"].obstacle(name)
        for attr in ("vertices", "p1", "p2"):
            if hasattr(a, attr):
                np.testing.assert_array_equal(getattr(a, attr), getattr(b, attr))


def test_capsule(cases):
    for case in cases.values():
        cap = case.capsule
        assert cap.name == "capsule"
        np.testing.assert_allclose(cap.p1, [-3.0, 0, 0], atol=SI_TOL)
        np.testing.assert_allclose(cap.p2, [6.0, 0, 0], atol=SI_TOL)
        assert cap.radius == pytest.approx(0.55, abs=SI_TOL)
        np.testing.assert_allclose(cap.axis, [1, 0, 0])


def test_targets(cases):
    t1 = cases["case1"].target
    np.testing.assert_allclose(
        t1, [[1, 0, 0, 3.0], [0, -1, 0, 0], [0, 0, -1, 0.95], [0, 0, 0, 1]], atol=SI_TOL
    )
    t2 = cases["case2"].target
    np.testing.assert_allclose(t2[:3, 3], [3.0, 0.6364, 0.6764], atol=SI_TOL)
    np.testing.assert_allclose(
        t2[:3, :3], Rotation.from_euler("x", 135, degrees=True).as_matrix(), atol=SI_TOL
    )
    # docs/decisions.md, Target orientation: the tool axis (z of frame 3) points into the capsule side at
    # 45 deg
    np.testing.assert_allclose(t2[:3, 2], -np.array([0, 1, 1]) / math.sqrt(2), atol=SI_TOL)


def test_target_above_target_box(cases):
    # docs/decisions.md, Other slips in the paper's text: case 1's point is 100 mm above O5's top, case 2's
    # 78.3 mm from O9's top face
    for name, box, gap_mm in (("case1", "O5", 100.0), ("case2", "O9", 78.3)):
        case = cases[name]
        obs = case.obstacle(box)
        tool = case.target[:3, 2]
        top = int(np.argmax(-(obs.normals @ tool)))  # the face whose outward normal opposes the tool axis
        gap = obs.normals[top] @ case.target[:3, 3] - obs.offsets[top]
        assert gap == pytest.approx(gap_mm * MM, abs=0.05 * MM)
        np.testing.assert_allclose(obs.normals[top], -tool, atol=1e-6)


def test_bounds_table4(cases):
    for name, rows in TABLE_4_BOUNDS.items():
        case = cases[name]
        assert case.variable_names == ("dx", "dy", "dz", "alpha", "beta", "gamma")
        expected = np.array(rows, dtype=float)
        expected[:3] *= MM
        expected[3:] *= DEG
        assert case.bounds.shape == (6, 2)
        np.testing.assert_allclose(case.bounds, expected, atol=SI_TOL)


def test_limits_and_settings(cases):
    for case in cases.values():
        np.testing.assert_array_equal(case.q_start, np.zeros(12))
        np.testing.assert_allclose(case.joint_lower, np.full(12, -math.pi), atol=SI_TOL)
        np.testing.assert_allclose(case.joint_upper, np.full(12, math.pi), atol=SI_TOL)
        np.testing.assert_allclose(case.v_max, np.full(12, 120 * DEG), atol=SI_TOL)
        np.testing.assert_allclose(case.a_max, np.full(12, 200 * DEG), atol=SI_TOL)
        assert case.T_max == 20.0
        assert case.clearance_threshold == pytest.approx(0.05, abs=SI_TOL)
        assert case.epsilon == pytest.approx(0.005, abs=SI_TOL)
        assert case.slice_spacing == pytest.approx(0.05, abs=SI_TOL)
        assert case.objective == {"energy": "path", "w1": 0.5, "w2": 0.5, "w_prime": 1.0}
        common = {"c1": 2.0, "c2": 2.0, "tol": 0.001, "patience": 15, "max_iter": 500}
        assert case.pso == {
            "layer1": {"w": 0.8, "phi": 0.15, "n_particles": 15, **common},
            "layer2": {"w": 1.2, "phi": 0.15, "n_particles": 10, **common},
            "single": {"w": 0.8, "phi": 0.10, "n_particles": 10, **common},
        }
        assert isinstance(case.pso["layer1"]["n_particles"], int)
        assert case.robot is None
        assert case.robot_path == (ROOT / "urdf" / "taccs.urdf").resolve()  # urdf/ links to taccs/data/urdf


# ---------------------------------------------------------------- polytope geometry


def test_box_faces_planar_convex_outward(cases):
    for case in cases.values():
        for box in _boxes(case):
            v = box.vertices
            centroid = v.mean(axis=0)
            np.testing.assert_allclose(np.linalg.norm(box.normals, axis=1), 1.0, atol=GEOM_TOL)
            for k, face in enumerate(box.faces):
                pts = v[face]
                # planar: every loop vertex on the face plane
                np.testing.assert_allclose(pts @ box.normals[k], box.offsets[k], atol=GEOM_TOL)
                # counter-clockwise seen from outside and convex: every corner turns about the normal
                turns = np.cross(pts - np.roll(pts, 1, axis=0), np.roll(pts, -1, axis=0) - pts)
                assert (turns @ box.normals[k] > 0).all(), f"{box.name} face {k}"
                # outward
                assert box.normals[k] @ (pts.mean(axis=0) - centroid) > 0
            # convex polytope: all vertices inside every face plane
            assert (v @ box.normals.T - box.offsets <= GEOM_TOL).all()


def test_boxes_match_convex_hull(cases):
    """scipy's ConvexHull (Qhull) of the vertices has the same planes and volume as our faces."""
    for case in cases.values():
        for box in _boxes(case):
            hull = ConvexHull(box.vertices)
            hull_planes = np.unique(np.round(hull.equations, 9), axis=0)  # (normal, -offset) per facet
            ours = np.unique(np.round(np.c_[box.normals, -box.offsets], 9), axis=0)
            np.testing.assert_allclose(ours, hull_planes, atol=1e-8)
            # divergence theorem over our oriented faces
            vol = sum(
                np.dot(box.vertices[f[0]], np.cross(box.vertices[f[i]], box.vertices[f[i + 1]])) / 6
                for f in box.faces
                for i in range(1, len(f) - 1)
            )
            assert vol == pytest.approx(hull.volume, rel=1e-9)


def test_box_volumes_closed_form(cases):
    assert ConvexHull(cases["case1"].obstacle("O1").vertices).volume == pytest.approx(0.3 * 0.3 * 0.8)
    # O10: 240 x 240 x 400 mm, tilted 45 deg
    assert ConvexHull(cases["case2"].obstacle("O10").vertices).volume == pytest.approx(
        0.24 * 0.24 * 0.4, rel=1e-4
    )


def test_contains(cases):
    o5 = cases["case1"].obstacle("O5")
    pts = np.array([[3.0, 0.0, 0.8], [3.0, 0.0, 0.86], [3.2, 0.0, 0.8]])
    np.testing.assert_array_equal(o5.contains(pts), [True, False, False])
    assert o5.contains(pts[1], margin=0.011)


def test_arrays_read_only(cases):
    case = cases["case1"]
    for arr in (case.target, case.bounds, case.q_start, case.v_max, case.obstacle("O1").vertices):
        with pytest.raises(ValueError):
            arr[0] = 1.0


_ROTATIONS = st.builds(
    lambda q: Rotation.from_quat(q).as_matrix(),
    st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda q: np.linalg.norm(q) > 0.1),
)


@settings(max_examples=40, deadline=None)
@given(
    rot=_ROTATIONS,
    size=st.lists(st.floats(100, 1000), min_size=3, max_size=3),
    centre=st.lists(st.floats(-5000, 5000), min_size=3, max_size=3),
)
def test_rounded_tilted_boxes_accepted(rot, size, centre):
    """Any box rotated arbitrarily and rounded to 0.01 mm, as Table A1 is, passes the planarity tolerance."""
    lo, hi = -np.array(size) / 2, np.array(size) / 2
    loop = [(lo[0], lo[1]), (hi[0], lo[1]), (hi[0], hi[1]), (lo[0], hi[1])]
    local = np.array([(x, y, lo[2]) for x, y in loop] + [(x, y, hi[2]) for x, y in loop])
    mm = np.round(local @ rot.T + np.array(centre), 2)
    box = BoxObstacle("T", mm * MM)
    assert box.n_faces == 6
    hull = ConvexHull(box.vertices)
    assert hull.volume == pytest.approx(np.prod(size) * MM**3, rel=1e-3)
    assert PLANARITY_TOL == pytest.approx(0.02 * MM)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), flip=st.integers(0, 2**16 - 1))
def test_random_convex_polytopes(seed, flip):
    """Triangulated hulls of random points, with faces in arbitrary winding, load and match Qhull's planes."""
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(12, 3))
    hull = ConvexHull(pts)
    verts = pts[hull.vertices]
    remap = {int(old): new for new, old in enumerate(hull.vertices)}
    faces = [np.array([remap[int(i)] for i in tri]) for tri in hull.simplices]
    faces = [f[::-1] if (flip >> (k % 16)) & 1 else f for k, f in enumerate(faces)]
    box = BoxObstacle("R", verts, tuple(faces))
    planes = dict(zip(map(tuple, hull.simplices), hull.equations, strict=True))
    for k, face in enumerate(box.faces):
        tri = next(t for t in planes if {remap[int(i)] for i in t} == {int(i) for i in face})
        np.testing.assert_allclose(box.normals[k], planes[tri][:3], atol=1e-9)
        np.testing.assert_allclose(box.offsets[k], -planes[tri][3], atol=1e-9)
    probe = rng.normal(size=(50, 3))
    inside_hull = (probe @ hull.equations[:, :3].T + hull.equations[:, 3] <= 0).all(axis=1)
    np.testing.assert_array_equal(box.contains(probe), inside_hull)


def test_reversed_loops_are_reoriented():
    cube = np.array(
        [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1.0]]
    )
    faces = [(0, 1, 2, 3), (7, 6, 5, 4), (4, 5, 1, 0), (1, 2, 6, 5), (7, 6, 2, 3), (3, 0, 4, 7)]
    box = BoxObstacle("C", cube, tuple(np.array(f) for f in faces))
    expected = [[0, 0, -1], [0, 0, 1], [0, -1, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0]]
    np.testing.assert_allclose(box.normals, expected, atol=GEOM_TOL)


def test_direct_construction_errors():
    cube = np.array(
        [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1.0]]
    )
    dup = cube.copy()
    dup[6] = dup[7]
    with pytest.raises(GeometryError, match=r"obstacle X, field vertices\[6\]: vertices 7 and 8 coincide"):
        BoxObstacle("X", dup)
    bowtie = [(0, 1, 2, 3), (4, 5, 7, 6), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
    with pytest.raises(GeometryError, match=r"face 2 \(5-6-8-7\) is not a convex loop: it encloses no area"):
        BoxObstacle("X", cube, tuple(np.array(f) for f in bowtie))
    with pytest.raises(GeometryError, match=r"field radius: must be > 0"):
        CylinderObstacle("C", np.zeros(3), np.ones(3), 0.0)
    with pytest.raises(GeometryError, match=r"zero-length axis"):
        CylinderObstacle("C", np.ones(3), np.ones(3), 0.1)


# ---------------------------------------------------------------- broken files


BROKEN = [
    (
        "case2_published_o10.yaml",
        "O10",
        "vertices[6]",
        r"obstacle O10, field vertices\[6\]: vertices 7 and 8 coincide .*\(3580, 862\.67, 692\.97\) mm",
    ),
    (
        "nonplanar_face.yaml",
        "O5",
        "faces[1]",
        r"obstacle O5, field faces\[1\]: face 2 \(5-6-7-8\) is not planar: vertex 7 is 5 mm off",
    ),
    ("negative_radius.yaml", "O7", "radius", r"obstacle O7, field radius: must be > 0, got -150 mm"),
    ("missing_field.yaml", "O3", "p2", r"obstacle O3, field p2: missing field 'p2'"),
    (
        "unknown_unit.yaml",
        None,
        "units.length",
        r"field units\.length: unknown length unit 'inch'; known: mm, m",
    ),
    (
        "nonconvex_face.yaml",
        "A1",
        "faces[0]",
        r"obstacle A1, field faces\[0\]: face 1 \(5-4-3-2-1\) is not convex: its corner at vertex 4 is "
        r"reflex",
    ),
    ("nonconvex_polytope.yaml", "D1", None, r"obstacle D1, .*the polytope is not convex: vertex \d+ lies"),
    ("bounds_min_gt_max.yaml", None, "bounds.dz", r"field bounds\.dz: min > max: \[2\.2, 0\.82\] m"),
]


@pytest.mark.parametrize(("filename", "obstacle", "field", "pattern"), BROKEN, ids=[b[0] for b in BROKEN])
def test_broken_files_refused(filename, obstacle, field, pattern):
    path = DATA / filename
    with pytest.raises(CaseFileError, match=pattern) as info:
        load_case(path, load_robot=False)
    err = info.value
    assert str(path) in str(err)
    assert err.path == str(path)
    assert err.obstacle == obstacle
    if field is not None:
        assert err.field == field


def _mutations():
    def obstacle(d, name):
        items = d["obstacles"] if isinstance(d, dict) else d
        return next(o for o in items if o["name"] == name)

    def set_(path, value):
        def f(d):
            node = d
            for key in path[:-1]:
                node = obstacle(node, key) if isinstance(key, str) and key.startswith("O") else node[key]
            node[path[-1]] = value

        return f

    def delete(path):
        def f(d):
            node = d
            for key in path[:-1]:
                node = node[key]
            del node[path[-1]]

        return f

    return [
        (
            "unknown kind",
            set_(["obstacles", "O3", "kind"], "sphere"),
            r"obstacle O3, field kind: unknown obstacle kind",
        ),
        (
            "short vertex",
            set_(["obstacles", "O1", "vertices", 2], [1150, 750]),
            r"obstacle O1, field vertices\[2\]: must be a list of 3 numbers, got 2 values",
        ),
        (
            "short position",
            set_(["target", "position"], [3000, 0]),
            r"field target\.position: must be a list of 3",
        ),
        ("bad number", set_(["obstacles", "O4", "radius"], "big"), r"field radius: must be a finite number"),
        (
            "exponent as text",
            set_(["distance", "epsilon"], "5e0"),
            r"field distance\.epsilon: must be a finite number, got '5e0' \(YAML 1\.1",
        ),
        ("bool number", set_(["limits", "T_max"], True), r"field limits\.T_max: must be a finite number"),
        ("missing top", delete(["bounds"]), r"field bounds: missing field 'bounds'"),
        ("missing bound", delete(["bounds", "beta"]), r"field bounds\.beta: missing field 'beta'"),
        ("missing pso key", delete(["pso", "layer2", "phi"]), r"field pso\.layer2\.phi: missing field 'phi'"),
        (
            "float particles",
            set_(["pso", "single", "n_particles"], 10.5),
            r"field pso\.single\.n_particles: must be an integer",
        ),
        ("zero tol", set_(["pso", "layer1", "tol"], 0), r"field pso\.layer1\.tol: must be > 0"),
        ("typo field", set_(["distance", "epsilom"], 5), r"field distance\.epsilom: unknown field 'epsilom'"),
        (
            "unknown angle unit",
            set_(["units", "angle"], "grad"),
            r"unknown angle unit 'grad'; known: deg, rad",
        ),
        ("unknown time unit", set_(["units", "time"], "min"), r"unknown time unit 'min'"),
        (
            "two rotations",
            set_(["target", "rotation"], {"rpy": [0, 0, 0], "axis_angle": {"axis": [1, 0, 0], "angle": 0}}),
            r"field target\.rotation: must be exactly one of",
        ),
        (
            "zero axis",
            set_(["target", "rotation"], {"axis_angle": {"axis": [0, 0, 0], "angle": 10}}),
            r"axis must be non-zero",
        ),
        ("start outside", set_(["start", "q", 3], 200), r"field start\.q\[3\]: joint 4 starts at"),
        ("short start", set_(["start", "q"], [0] * 11), r"field start\.q: must be a list of 12 numbers"),
        (
            "bad joint range",
            set_(["limits", "joint_lower"], 180),
            r"field limits\.joint_lower: joint 1: lower",
        ),
        ("negative v_max", set_(["limits", "v_max"], -1), r"field limits\.v_max: must be > 0"),
        ("zero epsilon", set_(["distance", "epsilon"], 0), r"field distance\.epsilon: must be > 0, got 0 mm"),
        ("capsule radius", set_(["capsule", "radius"], -550), r"obstacle capsule, field capsule\.radius"),
        (
            "duplicate name",
            set_(["obstacles", "O2", "name"], "O1"),
            r"obstacle O1, field name: name 'O1' is used",
        ),
        (
            "box with 7 vertices",
            lambda d: obstacle(d, "O1")["vertices"].pop(),
            r"obstacle O1, field vertices: without an explicit faces list a box needs exactly 8 vertices",
        ),
        (
            "open polytope",
            set_(
                ["obstacles", "O1", "faces"],
                [[1, 2, 3, 4], [5, 6, 7, 8], [1, 2, 6, 5], [2, 3, 7, 6], [3, 4, 8, 7]],
            ),
            r"obstacle O1, field faces\[\d\]: the faces do not close",
        ),
        (
            "face index",
            set_(["obstacles", "O1", "faces"], [[1, 2, 3, 9]] * 6),
            r"face 1 names vertex 9, but there are 8 vertices",
        ),
        ("energy", set_(["objective", "energy"], 3), r"field objective\.energy: must be the name"),
        ("bad robot", set_(["robot"], ""), r"field robot: must be a path"),
    ]


@pytest.mark.parametrize(("label", "mutate", "pattern"), _mutations(), ids=[m[0] for m in _mutations()])
def test_malformed_values_refused(tmp_path, label, mutate, pattern):
    data = _case1_dict()
    mutate(data)
    path = _write(tmp_path, data)
    with pytest.raises(CaseFileError, match=pattern):
        load_case(path, load_robot=False)


def test_unreadable_files(tmp_path):
    with pytest.raises(CaseFileError, match=r"cannot read the case file"):
        load_case(tmp_path / "nope.yaml", load_robot=False)
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [unclosed\n")
    with pytest.raises(CaseFileError, match=r"not valid YAML"):
        load_case(bad, load_robot=False)
    bad.write_text("- just a list\n")
    with pytest.raises(CaseFileError, match=r"must be a mapping"):
        load_case(bad, load_robot=False)


def test_missing_urdf(tmp_path):
    data = _case1_dict()
    data["robot"] = "urdf/does_not_exist.urdf"
    with pytest.raises(CaseFileError, match=r"field robot: no URDF at .*does_not_exist\.urdf"):
        load_case(_write(tmp_path, data))


# ---------------------------------------------------------------- units and rotation specs


def test_si_file_equals_mm_deg_file(tmp_path, cases):
    """The same case written in m and rad loads to the same numbers."""
    data = _case1_dict()
    si = copy.deepcopy(data)
    si["units"] = {"length": "m", "angle": "rad", "time": "s"}
    for o in si["obstacles"]:
        for key in ("vertices",):
            if key in o:
                o[key] = [[c * MM for c in v] for v in o[key]]
        for key in ("p1", "p2"):
            if key in o:
                o[key] = [c * MM for c in o[key]]
        if "radius" in o:
            o["radius"] *= MM
    si["capsule"] = {
        k: ([c * MM for c in v] if isinstance(v, list) else v * MM) for k, v in data["capsule"].items()
    }
    si["target"]["position"] = [c * MM for c in data["target"]["position"]]
    si["target"]["rotation"] = {"rpy": [c * DEG for c in data["target"]["rotation"]["rpy"]]}
    for k in ("joint_lower", "joint_upper", "v_max", "a_max"):
        si["limits"][k] = data["limits"][k] * DEG
    for k, (lo, hi) in data["bounds"].items():
        f = MM if k in ("dx", "dy", "dz") else DEG
        si["bounds"][k] = [lo * f, hi * f]
    si["distance"] = {k: v * MM for k, v in data["distance"].items()}
    got = load_case(_write(tmp_path, si), load_robot=False)
    ref = cases["case1"]
    for attr in ("target", "bounds", "q_start", "joint_lower", "joint_upper", "v_max", "a_max"):
        np.testing.assert_allclose(getattr(got, attr), getattr(ref, attr), atol=SI_TOL, err_msg=attr)
    for a, b in zip(got.obstacles, ref.obstacles, strict=True):
        for attr in ("vertices", "p1", "p2"):
            if hasattr(a, attr):
                np.testing.assert_allclose(getattr(a, attr), getattr(b, attr), atol=SI_TOL)
    assert got.epsilon == pytest.approx(ref.epsilon)


@pytest.mark.parametrize("rpy", [(180, 0, 0), (135, 0, 0), (10, -30, 75), (-120, 45, 170)])
def test_rpy_matches_scipy(tmp_path, rpy):
    """rpy = [roll, pitch, yaw] is Rz(yaw) Ry(pitch) Rx(roll), as Eq. 2; scipy's intrinsic ZYX is the same."""
    data = _case1_dict()
    data["target"]["rotation"] = {"rpy": list(rpy)}
    case = load_case(_write(tmp_path, data), load_robot=False)
    expected = Rotation.from_euler("ZYX", rpy[::-1], degrees=True).as_matrix()
    np.testing.assert_allclose(case.target[:3, :3], expected, atol=SI_TOL)


@pytest.mark.parametrize(("axis", "angle"), [((1, 0, 0), 135), ((0, 2, 0), -40), ((1, -1, 3), 250)])
def test_axis_angle_matches_scipy(tmp_path, axis, angle):
    data = _case1_dict()
    data["target"]["rotation"] = {"axis_angle": {"axis": list(axis), "angle": angle}}
    case = load_case(_write(tmp_path, data), load_robot=False)
    k = np.array(axis, float) / np.linalg.norm(axis)
    expected = Rotation.from_rotvec(k * angle * DEG).as_matrix()
    np.testing.assert_allclose(case.target[:3, :3], expected, atol=SI_TOL)


def test_explicit_faces_in_file(tmp_path):
    """A general convex polytope (a tetrahedron) given by 1-based face loops in any winding."""
    data = _case1_dict()
    data["obstacles"].append(
        {
            "name": "T1",
            "kind": "box",
            "vertices": [[0, 0, 0], [100, 0, 0], [0, 100, 0], [0, 0, 100]],
            "faces": [[1, 2, 3], [1, 2, 4], [1, 3, 4], [2, 3, 4]],
        }
    )
    case = load_case(_write(tmp_path, data), load_robot=False)
    t1 = case.obstacle("T1")
    assert t1.n_faces == 4
    assert t1.contains(np.array([0.01, 0.01, 0.01])) and not t1.contains(np.array([0.05, 0.05, 0.05]))


# ---------------------------------------------------------------- Case API


def test_with_settings(cases):
    case = cases["case1"]
    new = case.with_settings(epsilon=0.002, T_max=15.0)
    assert new.epsilon == 0.002 and new.T_max == 15.0
    assert case.epsilon == pytest.approx(0.005) and case.T_max == 20.0
    assert new.obstacles is case.obstacles
    bad = case.bounds.copy()
    bad[0] = bad[0, ::-1]
    with pytest.raises(CaseFileError, match=r"field bounds\.dx: min > max"):
        case.with_settings(bounds=bad)
    with pytest.raises(CaseFileError, match=r"field epsilon: must be > 0"):
        case.with_settings(epsilon=-1.0)


def test_with_pso_and_objective(cases):
    case = cases["case2"]
    new = case.with_pso("layer1", w=0.6, n_particles=20)
    assert new.pso["layer1"]["w"] == 0.6 and new.pso["layer1"]["n_particles"] == 20
    assert new.pso["layer1"]["phi"] == 0.15 and case.pso["layer1"]["w"] == 0.8
    with pytest.raises(CaseFileError, match=r"field pso\.layer1\.n_particles: must be >= 1"):
        case.with_pso("layer1", n_particles=0)
    with pytest.raises(CaseFileError, match=r"unknown field 'omega'"):
        case.with_pso("layer1", omega=0.6)
    with pytest.raises(CaseFileError, match=r"unknown PSO layer 'layer3'"):
        case.with_pso("layer3", w=1.0)
    obj = case.with_objective(energy="effort", w1=0.3, w2=0.7)
    assert obj.objective == {"energy": "effort", "w1": 0.3, "w2": 0.7, "w_prime": 1.0}
    with pytest.raises(CaseFileError, match=r"field objective\.energy: unknown energy term 'paht'"):
        case.with_objective(energy="paht")


def test_obstacle_lookup(cases):
    assert cases["case1"].obstacle("capsule") is cases["case1"].capsule
    with pytest.raises(KeyError, match="no obstacle 'O9'"):
        cases["case1"].obstacle("O9")


def test_robot_argument_passed_through():
    sentinel = object()
    assert load_case(CASE1, robot=sentinel).robot is sentinel


def test_loads_robot_from_urdf():
    robot_mod = pytest.importorskip("taccs.kinematics.robot")
    case = load_case(CASE1)
    assert case.robot is not None
    assert isinstance(case.robot, robot_mod.Robot)
    assert Path(case.robot.urdf_path) == case.robot_path == (ROOT / "urdf" / "taccs.urdf").resolve()
    assert len(case.robot.joint_names) == case.q_start.shape[0] == 12


def test_settings_feed_planning_dataclasses(cases):
    pso = pytest.importorskip("taccs.planning.pso")
    objectives = pytest.importorskip("taccs.planning.objectives")
    case = cases["case1"]
    for layer, paper in (
        ("layer1", pso.PAPER_LAYER1),
        ("layer2", pso.PAPER_LAYER2),
        ("single", pso.PAPER_SINGLE),
    ):
        settings_ = pso.PSOSettings(**case.pso[layer])
        for key in ("w", "phi", "n_particles", "c1", "c2", "tol", "patience"):
            assert getattr(settings_, key) == getattr(paper, key), (layer, key)
    assert objectives.ObjectiveSettings(**case.objective) == objectives.ObjectiveSettings()
