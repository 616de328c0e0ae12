"""Tests of the envelope clearance DI (Eq. 6): envelope, scene, DI against brute force, containment, naming,
caps, the swept bound.

Oracles: Pinocchio (part poses at random configurations against the product of exponentials), exhaustive
enumeration (every element x face pair through the shape-level ``fun_CP_batch``, ``fun_DP_batch``,
``fun_PP_batch``, whose kernels ``tests/test_distance.py`` checks against sampling and QP oracles: this finds
errors of the pipeline's culling, containment and bookkeeping), closed forms (boxes at a known gap), and dense
sampling of the robot surface (swept bound). The comparison
with Coal's exact distances on >= 10,000 configurations per case is in ``tests/test_reference.py``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from taccs.case import load_case
from taccs.collision.clearance import ClearanceModel, min_distance, min_distance_batch, swept_bound
from taccs.collision.robot_envelope import RobotEnvelope
from taccs.collision.scene import Scene
from taccs.geometry.distance import fun_CP_batch, fun_DP_batch, fun_PP_batch
from taccs.geometry.envelope import n_edges
from taccs.obstacles import BoxObstacle, CylinderObstacle

ROOT = Path(__file__).resolve().parents[1]
CASES = {name: ROOT / "configs" / f"{name}.yaml" for name in ("case1", "case2")}
URDF = ROOT / "urdf" / "taccs.urdf"

#: Agreement of two exact computations of the same distance [m].
EXACT_TOL = 1e-9
#: Agreement of part poses with Pinocchio.
POSE_TOL = 1e-12
#: Table A1 / docs/decisions.md, Collision geometry: parts and the number of leading joints that move them.
N_MOVING = {
    "R1": 0,
    "R2": 1,
    "R3": 1,
    "R4": 2,
    "R5": 2,
    "R6": 2,
    "R7": 3,
    "R8": 3,
    "R9": 4,
    "R10": 5,
    "R11": 6,
    "R12": 6,
    "R13": 7,
    "R14": 7,
    "R15": 8,
    "R16": 8,
    "R17": 8,
    "R18": 9,
    "R19": 9,
    "R20": 10,
    "R21": 11,
    "R22": 12,
}


@pytest.fixture(scope="module")
def cases():
    return {name: load_case(path, load_robot=False) for name, path in CASES.items()}


def _random_q(rng: np.random.Generator, n: int, spread: float = math.pi) -> np.ndarray:
    return rng.uniform(-spread, spread, (n, 12))


# ------------------------------------------------------------------------------------------------ envelope
def test_parts_and_moving_joints_come_from_the_urdf():
    env = RobotEnvelope(URDF, 0.05)
    assert set(env.part_names) == set(N_MOVING)
    for part in env.parts:
        assert part.n_moving == N_MOVING[part.name], part.name
    assert {p.name for p in env.parts if p.kind == "box"} == {"R1", "R12"}
    assert len(env.face_vertices) == 12


@pytest.mark.parametrize("h", [0.05, 0.013, 0.4])
def test_slices_follow_the_spacing_rule(h):
    env = RobotEnvelope(URDF, h)
    for pi, part in enumerate(env.parts):
        if part.kind != "cylinder":
            continue
        T = part.T_part_home
        ends = T[:3, 3] + np.outer([-part.length / 2, part.length / 2], T[:3, 2])
        # n + 1 circles, n = ceil(L / h) except that a ratio within round-off of an integer
        # (0.3 m / 0.05 m = 6.000000000000001) does not add a slice; spacing L / n <= h.
        mine = env.circle_part == pi
        n = mine.sum() - 1
        assert n == max(1, math.ceil(part.length / h - 1e-9))
        assert part.spacing == pytest.approx(part.length / n, rel=1e-15)
        assert part.spacing <= h * (1 + 1e-9)
        centres = env.circle_centre[mine]
        np.testing.assert_allclose(centres[[0, -1]], ends, atol=EXACT_TOL)
        np.testing.assert_allclose(
            np.diff(centres, axis=0), np.broadcast_to((ends[1] - ends[0]) / n, (n, 3)), atol=1e-12
        )
        np.testing.assert_allclose(env.circle_normal[mine], np.tile(T[:3, 2], (n + 1, 1)), atol=1e-15)
        assert env.circle_is_end[mine][[0, -1]].all() and not env.circle_is_end[mine][1:-1].any()
        assert (env.disc_part == pi).sum() == 2


def test_part_poses_match_pinocchio():
    env = RobotEnvelope(URDF, 0.05)
    model = pin.buildModelFromUrdf(str(URDF))
    data = model.createData()
    geom = pin.buildGeomFromUrdf(model, str(URDF), pin.COLLISION)
    gdata = pin.GeometryData(geom)
    assert list(model.names)[1:] == list(env.robot.joint_names)  # joints in URDF order == q12 order
    q = _random_q(np.random.default_rng(1), 20)
    R, p = env.part_poses(q)
    for n in range(len(q)):
        pin.updateGeometryPlacements(model, data, geom, gdata, q[n])
        for i in range(len(env.parts)):
            np.testing.assert_allclose(R[n, i], gdata.oMg[i].rotation, atol=POSE_TOL)
            np.testing.assert_allclose(p[n, i], gdata.oMg[i].translation, atol=POSE_TOL)


# --------------------------------------------------------------------------------------------------- scene
def test_prisms_follow_section_3(cases):
    case = cases["case1"]
    scene = Scene.from_case(case)
    for obs in (*case.obstacles, case.capsule):
        poly = scene.polytopes[scene.index(obs.name)]
        if isinstance(obs, CylinderObstacle):
            assert poly.n_edges == n_edges(obs.radius, case.epsilon)
            assert 0 < poly.epsilon_actual <= case.epsilon
            # The true cylinder lies inside, every prism vertex within epsilon of it.
            rng = np.random.default_rng(0)
            axis = (obs.p2 - obs.p1) / np.linalg.norm(obs.p2 - obs.p1)
            u = np.cross(axis, [0.3, 0.5, 0.7])
            u /= np.linalg.norm(u)
            w = np.cross(axis, u)
            t, a = rng.uniform(0, 1, 2000), rng.uniform(0, 2 * np.pi, 2000)
            pts = (
                obs.p1
                + np.outer(t, obs.p2 - obs.p1)
                + obs.radius * (np.outer(np.cos(a), u) + np.outer(np.sin(a), w))
            )
            assert (pts @ poly.normals.T <= poly.offsets + 1e-12).all()
            rel = poly.vertices - obs.p1
            radial = np.linalg.norm(rel - np.outer(rel @ axis, axis), axis=1)
            assert (radial - obs.radius <= case.epsilon + 1e-12).all()
        centre = poly.vertices.mean(axis=0)
        assert (poly.normals @ centre < poly.offsets).all()  # outward normals
        for face, nrm, off in zip(poly.faces, poly.normals, poly.offsets, strict=True):
            np.testing.assert_allclose(poly.vertices[face] @ nrm, off, atol=1e-12)


# -------------------------------------------------------------------------------------------- brute force
def _sphere_keep(c, r, ie, jf, fc, fr):
    """Element x face pairs whose bounding spheres could hold the minimum (a simple, conservative cut)."""
    gap = np.linalg.norm(c[ie] - fc[jf], axis=1)
    return gap - r[ie] - fr[jf] <= (gap + r[ie] + fr[jf]).min()


def _brute_force(model: ClearanceModel, q12: np.ndarray) -> float:
    """Eq. 6 over the element x face pairs with the geometry helper's kernels, plus containment."""
    env, sc = model.env, model.scene
    R, p = env.transforms(q12)
    R, p = R[0], p[0]
    k = env.part_n_moving
    Rp, pp = env.part_poses(q12)
    best = np.inf
    faces, counts = sc.face_verts, sc.face_nverts
    fc = np.array([faces[k, : counts[k]].mean(axis=0) for k in range(len(faces))])
    fr = np.linalg.norm(faces - fc[:, None], axis=2).max(axis=1)
    for kind in ("circle", "disc"):
        part = getattr(env, f"{kind}_part")
        c = np.einsum("kij,kj->ki", R[k[part]], getattr(env, f"{kind}_centre")) + p[k[part]]
        n = np.einsum("kij,kj->ki", R[k[part]], getattr(env, f"{kind}_normal"))
        r = getattr(env, f"{kind}_radius")
        ie, jf = np.meshgrid(np.arange(len(c)), np.arange(len(faces)), indexing="ij")
        ie, jf = ie.ravel(), jf.ravel()
        ok = model.allowed[part[ie], sc.face_obstacle[jf]]
        ie, jf = ie[ok], jf[ok]
        ok = _sphere_keep(c, r, ie, jf, fc, fr)
        ie, jf = ie[ok], jf[ok]
        fn = fun_CP_batch if kind == "circle" else fun_DP_batch
        d, _, _ = fn(c[ie], n[ie], r[ie], faces[jf], counts[jf])
        best = min(best, d.min())
        for o, poly in enumerate(sc.polytopes):
            mask = model.allowed[part, o]
            if (np.all(c[mask] @ poly.normals.T <= poly.offsets, axis=1)).any():
                best = 0.0
    fv = np.einsum("kij,kvj->kvi", R[k[env.face_part]], env.face_vertices) + p[k[env.face_part]][:, None]
    ie, jf = np.meshgrid(np.arange(len(fv)), np.arange(len(faces)), indexing="ij")
    ie, jf = ie.ravel(), jf.ravel()
    ok = model.allowed[env.face_part[ie], sc.face_obstacle[jf]]
    cen = fv.mean(axis=1)
    ok &= _sphere_keep(cen, np.linalg.norm(fv - cen[:, None], axis=2).max(axis=1), ie, jf, fc, fr)
    d, _, _ = fun_PP_batch(fv[ie[ok]], None, faces[jf[ok]], counts[jf[ok]])
    best = min(best, d.min())
    for pi, part in enumerate(env.parts):  # obstacle vertices inside robot parts
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = Rp[0, pi], pp[0, pi]
        for o, poly in enumerate(sc.polytopes):
            if not model.allowed[pi, o]:
                continue
            loc = (poly.vertices - T[:3, 3]) @ T[:3, :3]
            if part.kind == "box":
                inside = np.all(np.abs(loc) <= part.size / 2, axis=1)
            else:
                inside = (np.abs(loc[:, 2]) <= part.length / 2) & (
                    np.hypot(loc[:, 0], loc[:, 1]) <= part.radius
                )
            if inside.any():
                best = 0.0
    return float(best)


def _near_configs(case, rng, n):
    """Configurations on the way from home towards random ones: many close to obstacles, some touching."""
    q = _random_q(rng, n)
    return q * rng.uniform(0.05, 0.6, (n, 1))


@pytest.mark.parametrize("name", ["case1", "case2"])
def test_di_equals_brute_force(cases, name):
    case = cases[name]
    model = ClearanceModel.for_problem(case.robot_path, case)
    rng = np.random.default_rng(7)
    # Home, and two configurations whose clearance is small and set by some other pair than at home.
    cand = _random_q(rng, 400)
    pre = model.distance_batch(cand)
    pick = [i for i in range(len(cand)) if 0 < pre.distance[i] < 0.25 and pre.pair(i)[0] != "R3"][:2]
    assert len(pick) == 2
    qs = np.concatenate([np.zeros((1, 12)), cand[pick]])
    batch = model.distance_batch(qs)
    for q, d in zip(qs, batch.distance, strict=True):
        assert d == pytest.approx(_brute_force(model, q[None]), abs=EXACT_TOL)


def test_batch_equals_single_and_caps(cases):
    case = cases["case1"]
    q = _near_configs(case, np.random.default_rng(3), 40)
    batch = min_distance_batch(case, q)
    for i in range(0, 40, 7):
        single = min_distance(case, q[i])
        assert single.distance == batch.distance[i]
        assert single.lower_bound == batch.lower_bound[i]
        assert single.pair == batch.pair(i)
        np.testing.assert_array_equal(single.point_robot, batch.point_robot[i])
    np.testing.assert_allclose(
        np.linalg.norm(batch.point_robot - batch.point_obstacle, axis=1), batch.distance, atol=EXACT_TOL
    )
    cap = 0.1
    capped = min_distance_batch(case, q, cap=cap)
    below = batch.distance < cap
    np.testing.assert_allclose(capped.distance[below], batch.distance[below], atol=EXACT_TOL)
    assert (
        (capped.distance[~below] == cap).all()
        and capped.capped[~below].all()
        and not capped.capped[below].any()
    )
    assert (capped.lower_bound <= batch.lower_bound + EXACT_TOL).all()
    assert capped.lower_bound[below] == pytest.approx(batch.lower_bound[below], abs=EXACT_TOL)


# ----------------------------------------------------------------------------------------- closed forms,
# naming
def test_home_pair_is_r3_and_the_capsule(cases):
    case = cases["case1"]
    res = min_distance(case, np.zeros(12))
    # R3 (J2 housing, radius 180 mm about y at z = 1010 mm) over the capsule prism's top edge region.
    eps = Scene.from_case(case).polytopes[-1].epsilon_actual
    assert res.pair == ("R3", "capsule")
    assert res.distance == pytest.approx(1.010 - 0.180 - 0.550 - eps, abs=1e-3)
    assert res.lower_bound <= 1.010 - 0.180 - 0.550


@pytest.mark.parametrize("gap", [0.03, 0.2])
def test_box_above_the_tool_is_named_and_at_the_gap(cases, gap):
    top = 6.6805  # docs/decisions.md, Collision geometry: R22 ends at 6680.5 mm
    case = cases["case1"].with_settings(
        obstacles=(BoxObstacle.axis_aligned("Otop", (-0.2, -0.2, top + gap), (0.2, 0.2, top + 0.5)),)
    )
    res = min_distance(case, np.zeros(12))
    assert res.pair == ("R22", "Otop")
    assert res.distance == pytest.approx(gap, abs=EXACT_TOL)  # the end disc and the box face are exact
    assert res.lower_bound == pytest.approx(
        max(gap - ClearanceModel.for_problem(case.robot_path, case).env.parts[21].spacing / 2, 0.0)
    )
    assert res.point_obstacle[2] == pytest.approx(top + gap)


def test_containment_is_collision(cases):
    base = cases["case1"]
    # An obstacle wholly inside R5 (upper arm of arm 1: radius 198 mm about x=0, y=540 mm, z 1010..2504 mm).
    inner = BoxObstacle.axis_aligned("Oin", (-0.05, 0.49, 1.6), (0.05, 0.59, 1.7))
    res = min_distance(base.with_settings(obstacles=(inner,)), np.zeros(12))
    assert res.distance == 0.0 and res.lower_bound == 0.0 and res.pair == ("R5", "Oin")
    # The whole robot (but R1, R2 near the capsule) inside one big box: no element crosses a face.
    big = BoxObstacle.axis_aligned("Obig", (-3, -3, 0.3), (3, 3, 9))
    res = min_distance(base.with_settings(obstacles=(big,)), np.zeros(12))
    assert res.distance == 0.0 and res.lower_bound == 0.0 and res.pair[1] == "Obig"
    # A cylinder obstacle inside R16 (arm 2 upper arm, radius 110 mm about x=0, y=300 mm, z 4816..5646 mm).
    rod = CylinderObstacle("Orod", np.array([0.0, 0.3, 5.0]), np.array([0.0, 0.3, 5.3]), 0.03)
    res = min_distance(base.with_settings(obstacles=(rod,)), np.zeros(12))
    assert res.distance == 0.0 and res.pair == ("R16", "Orod")


def test_mounted_parts_ignore_the_capsule(cases):
    case = cases["case1"].with_settings(obstacles=())
    model = ClearanceModel.for_problem(case.robot_path, case)
    res = model.distance(np.zeros(12))
    assert res.pair[0] not in ("R1", "R2")  # R1 lies inside the capsule, R2 stands in it
    assert not model.allowed[model.env.part_index("R1"), -1] and model.allowed[model.env.part_index("R3"), -1]


# ------------------------------------------------------------------------------------------------ swept bound
def test_swept_bound_bounds_every_surface_point(cases):
    case = cases["case1"]
    model = ClearanceModel.for_problem(case.robot_path, case)
    env = model.env
    radii = swept_bound(case)
    assert radii.shape == (12,) and (radii > 0).all()
    rng = np.random.default_rng(11)
    q = _random_q(rng, 200)
    R, p = env.transforms(q)
    # Rim points of every slice circle and the box corners, in frame 1 at home.
    ang = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    pts, owner = [], []
    for n_vec, c, r, part in zip(
        env.circle_normal, env.circle_centre, env.circle_radius, env.circle_part, strict=True
    ):
        u = np.cross(n_vec, [0.3, 0.5, 0.7])
        u /= np.linalg.norm(u)
        w = np.cross(n_vec, u)
        pts.append(c + r * (np.outer(np.cos(ang), u) + np.outer(np.sin(ang), w)))
        owner += [part] * len(ang)
    pts.append(env.face_vertices.reshape(-1, 3))
    owner += list(np.repeat(env.face_part, 4))
    pts, owner = np.concatenate(pts), np.array(owner)
    k = env.part_n_moving[owner]
    world = np.einsum("nkij,kj->nki", R[:, k], pts) + p[:, k]
    for qi in range(12):
        # Joint qi's axis is moved by the joints before it: T_qi maps its home axis and origin.
        moved = k > qi
        a = R[:, qi] @ env.joint_axis0[qi]
        o = R[:, qi] @ env.joint_origin0[qi] + p[:, qi]
        rel = world[:, moved] - o[:, None]
        dist = np.linalg.norm(rel - np.einsum("nk,ni->nki", np.einsum("nki,ni->nk", rel, a), a), axis=2)
        assert dist.max() <= radii[qi] + 1e-12, f"joint {qi + 1}"
    # Displacement along joint-space segments.
    qb = q + rng.uniform(-0.3, 0.3, q.shape)
    Rb, pb = env.transforms(qb)
    moved = np.linalg.norm(np.einsum("nkij,kj->nki", Rb[:, k], pts) + pb[:, k] - world, axis=2).max(axis=1)
    assert (moved <= np.abs(qb - q) @ radii + 1e-12).all()


def test_models_are_explicit_objects(cases):
    """A model built from a robot and a problem gives what the case's own (kept) model gives; the module
    functions take either, and refuse anything else by name."""
    case = cases["case1"]
    assert case.clearance_model is case.clearance_model  # built once per case, kept by the case
    model = ClearanceModel.for_problem(case.robot_path, case)
    assert model is not case.clearance_model
    q = np.random.default_rng(3).uniform(-np.pi, np.pi, (5, 12))
    a, b = min_distance_batch(model, q), min_distance_batch(case, q)
    np.testing.assert_array_equal(a.distance, b.distance)
    np.testing.assert_array_equal(swept_bound(model), swept_bound(case))
    with pytest.raises(TypeError, match="ClearanceModel or a Case"):
        min_distance(object(), q[0])


@pytest.mark.parametrize("name", ["case1", "case2"])
def test_compiled_kernel_equals_numpy_reference(cases, name):
    """The compiled kernel (taccs.collision._compiled) against the numpy pipeline, the reference: DI and the
    lower bound to 1e-12 on random and planner-like configurations, with and without a cap; the same pair
    wherever the distance is positive and attained by one pair only (ties may pick either), and the closest
    points at that distance."""
    from taccs.collision import _kernel_choice

    case = cases[name]
    model = case.clearance_model
    rng = np.random.default_rng(11)
    q_rand = rng.uniform(-np.pi, np.pi, (600, 12))
    q_near = case.q_start + rng.normal(0.0, 0.4, (600, 12))
    q = np.vstack([q_rand, q_near])
    out = (
        np.empty(1),
        np.empty(1),
        np.empty(1, np.intp),
        np.empty(1, np.intp),
        np.empty((1, 3)),
        np.empty((1, 3)),
    )
    assert _kernel_choice.wait_compiled((q[:1], 1.0, *model._tables, *out)) is not None
    for cap in (None, 0.1):
        fast, ref = model.distance_batch(q, cap), model.reference_batch(q, cap)
        np.testing.assert_allclose(fast.distance, ref.distance, rtol=0, atol=1e-12)
        np.testing.assert_allclose(fast.lower_bound, ref.lower_bound, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(fast.capped, ref.capped)
        assert 0.05 < np.mean(ref.distance == 0.0) < 0.95  # both regimes are exercised
        pos = (ref.distance > 0) & ~ref.capped
        same = fast.part[pos] == ref.part[pos]
        assert same.mean() > 0.99  # the rest are ties
        d_fast = np.linalg.norm(fast.point_robot - fast.point_obstacle, axis=1)
        np.testing.assert_allclose(d_fast[pos], ref.distance[pos], rtol=0, atol=1e-9)


def test_clearance_rejects_nan(cases):
    q = np.zeros(12)
    q[3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        min_distance(cases["case1"], q)
