"""PairDistances on the shipped case 1 against a straightforward reference, in the planner's call patterns.

The reference is written out here, independent of the class: its own Pinocchio GeometryData with one
pair per (part, obstacle) name, forward kinematics and ``pin.computeDistance`` per configuration and pair,
and the gradient of the module docstring, ``n . (w_j x x + v_j)``, from the robot's screws
(``Robot.joint_transforms``, not Pinocchio's Jacobian) and the reference's own closest points; central
finite differences check the gradients once more. Random configurations of case 1 put some parts inside
obstacles: those pairs (negative distances, Coal's EPA) are checked too.

Coal's per-pair solvers keep state from one query to the next, so the same query asked after different ones
agrees to GJK's tolerance, not bit for bit: distances of apart pairs to ~1e-9 m, their closest points (and so
the gradients) to ~1e-5 (a closest point on a flat face moves by sqrt(2 R dd)), overlapping pairs to EPA's
tolerance (1e-6 m; their normals to ~1e-2). Fresh objects asked the same queries in the same order agree bit
for bit: those tests compare at 1e-12.
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from taccs.case import load_case
from taccs.collision.pair_gradients import GJK_TOLERANCE, PairDistances

#: After different query histories (measured on 40 seeds: 6e-10 m, 8e-5 m/rad, 7e-3 m/rad overlapping).
#: Apart pairs [m]; overlapping pairs (EPA, tolerance 1e-6) [m].
SAME_ATOL = 1e-8
DEPTH_ATOL = 1e-5
#: ... and within a millimetre of contact, where GJK's witness points are least accurate [m].
NEAR_CONTACT_ATOL = 1e-7
#: Gradients against the reference's formula [m/rad]: apart, overlapping (EPA's normal).
GRADIENT_ATOL = 2e-4
DEPTH_GRADIENT_ATOL = 3e-2
#: The same queries in the same order: only the two formulas of the screws differ [m/rad].
EXACT_ATOL = 1e-12
#: Central-difference step [rad] and agreement [m/rad].
STEP = 1e-5
FD_ATOL = 2e-4


class Reference:
    """Distances, closest points and normals of the pairs of ``PairDistances.pairs``, one Coal query each."""

    def __init__(self, case) -> None:  # noqa: ANN001
        ref = case.reference_model
        self.robot, self.model = case.robot, ref.model
        self.data = self.model.createData()
        n_robot = len(ref.part_names)
        self.geom = pin.GeometryModel()
        for obj in ref.geom.geometryObjects:
            self.geom.addGeometryObject(obj)
        self.pairs = PairDistances(ref, case.robot).pairs
        self.moving = []
        for part, obstacle in self.pairs:
            a, b = ref.part_names.index(part), n_robot + ref.obstacle_names.index(obstacle)
            self.geom.addCollisionPair(pin.CollisionPair(a, b))
            self.moving.append(ref.geom.geometryObjects[a].parentJoint)
        self.gdata = pin.GeometryData(self.geom)
        for request in self.gdata.distanceRequests:
            request.gjk_tolerance = GJK_TOLERANCE
            request.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess

    def query(self, q12):  # noqa: ANN001, ANN201
        """(d (P,), x (P, 3) on the part, y (P, 3) on the obstacle, Coal's normal (P, 3)) at one q."""
        pin.updateGeometryPlacements(self.model, self.data, self.geom, self.gdata, np.asarray(q12))
        d, x, y, normal = [], [], [], []
        for k in range(len(self.pairs)):
            res = pin.computeDistance(self.geom, self.gdata, k)
            d.append(res.min_distance)
            x.append(res.getNearestPoint1())
            y.append(res.getNearestPoint2())
            normal.append(res.normal.copy())  # a view of the result's memory
        return np.array(d), np.array(x), np.array(y), np.array(normal)

    def distances(self, q):  # noqa: ANN001, ANN201
        return np.array([self.query(row)[0] for row in q])

    def gradients(self, q12):  # noqa: ANN001, ANN201
        """(P, 12): n . (w_j x x + v_j) for the joints j that move each pair's part."""
        d, x, y, normal = self.query(q12)
        R, p = self.robot.joint_transforms(q12)
        screws = self.robot.space_screws
        w = np.einsum("jab,jb->ja", R[0, :12], screws[:, :3])
        v = np.einsum("jab,jb->ja", R[0, :12], screws[:, 3:]) + np.cross(p[0, :12], w)
        g = np.zeros((len(d), 12))
        for c in range(len(d)):
            n = (x[c] - y[c]) / np.linalg.norm(x[c] - y[c]) if d[c] > 0 else -normal[c]
            for j in range(self.moving[c]):
                g[c, j] = n @ (np.cross(w[j], x[c]) + v[j])
        return d, g


@pytest.fixture(scope="module")
def case1():  # noqa: ANN201
    return load_case("case1")


@pytest.fixture(scope="module")
def pairs(case1) -> PairDistances:  # noqa: ANN001
    return PairDistances(case1.reference_model, case1.robot)


@pytest.fixture(scope="module")
def reference(case1) -> Reference:  # noqa: ANN001
    return Reference(case1)


def _batches(rng: np.random.Generator) -> list[np.ndarray]:
    """Random configurations in the planner's patterns: independent rows, arm 2 moving with arm 1 fixed
    (the second segment's samples), arm 1 moving with arm 2 fixed, one configuration, repeated rows."""
    q = rng.uniform(-np.pi, np.pi, (4, 12))
    arm2 = np.repeat(rng.uniform(-np.pi, np.pi, (1, 12)), 5, axis=0)
    arm2[:, 6:] = rng.uniform(-np.pi, np.pi, (5, 6))
    arm1 = np.repeat(rng.uniform(-np.pi, np.pi, (1, 12)), 4, axis=0)
    arm1[:, :6] = rng.uniform(-np.pi, np.pi, (4, 6))
    return [q, arm2, arm1, q[:1], np.repeat(q[1:2], 3, axis=0)]


def _close(actual, expected, overlapping, atol, depth_atol):  # noqa: ANN001, ANN202
    np.testing.assert_allclose(actual[~overlapping], expected[~overlapping], rtol=0.0, atol=atol)
    np.testing.assert_allclose(actual[overlapping], expected[overlapping], rtol=0.0, atol=depth_atol)


def test_random_case1_configurations_include_overlapping_pairs(pairs, reference) -> None:  # noqa: ANN001
    # The seeds of the tests below reach inside obstacles (negative distances) as well as far from them.
    q = np.random.default_rng(0).uniform(-np.pi, np.pi, (8, 12))
    d = reference.distances(q)
    assert (d < 0).sum() >= 3 and (d > 0.5).sum() > 100
    _close(pairs.all_distances(q), d, d < 1e-9, SAME_ATOL, DEPTH_ATOL)


@settings(max_examples=6, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_all_distances_match_the_reference(pairs, reference, seed: int) -> None:  # noqa: ANN001
    for q in _batches(np.random.default_rng(seed)):
        d = pairs.all_distances(q)
        expected = reference.distances(q)
        assert d.shape == (len(q), len(pairs))
        _close(d, expected, expected < 1e-9, SAME_ATOL, DEPTH_ATOL)


def test_fresh_objects_agree_bit_for_bit(case1) -> None:  # noqa: ANN001
    # Both fresh, both asked every pair of each configuration in turn: the same Coal queries, same order.
    pairs, reference = PairDistances(case1.reference_model, case1.robot), Reference(case1)
    q = np.random.default_rng(4).uniform(-np.pi, np.pi, (6, 12))
    d, g = pairs.evaluate(q)
    overlapping = 0
    for t in range(len(q)):
        expected_d, expected_g = reference.gradients(q[t])
        np.testing.assert_array_equal(d[t], expected_d)
        np.testing.assert_allclose(g[t], expected_g, rtol=0.0, atol=EXACT_ATOL)
        overlapping += int((expected_d < 0).sum())
    assert overlapping >= 3
    pairs, reference = PairDistances(case1.reference_model, case1.robot), Reference(case1)
    for row in q:
        np.testing.assert_array_equal(pairs.all_distances(row[None]), reference.distances(row[None]))


def test_an_overlapping_pair_at_several_configurations_keeps_each_normal(case1) -> None:  # noqa: ANN001
    # Coal's normal is a view of the pair's result: the next query of that pair used to overwrite it, so the
    # gradient of an overlapping pair selected at several configurations followed the last one's normal.
    q = np.random.default_rng(0).uniform(-np.pi, np.pi, (4, 12))
    d = Reference(case1).distances(q)
    c = int(np.argmax((d < -1e-3).sum(axis=0)))  # a pair overlapping at several of them
    rows = np.flatnonzero(d[:, c] < -1e-3)
    assert len(rows) >= 2
    select = np.zeros(d.shape, dtype=bool)
    select[rows, c] = True
    together = PairDistances(case1.reference_model, case1.robot).evaluate(q, select)[1]
    # One configuration per call, in the same order: the same queries of that pair.
    alone = PairDistances(case1.reference_model, case1.robot)
    for t in rows:
        one = np.zeros(d.shape, dtype=bool)
        one[t, c] = True
        np.testing.assert_array_equal(together[t, c], alone.evaluate(q, one)[1][t, c])


def test_all_distances_of_no_configuration(pairs) -> None:  # noqa: ANN001
    assert pairs.all_distances(np.zeros((0, 12))).shape == (0, len(pairs))
    with pytest.raises(ValueError, match="finite"):
        pairs.all_distances(np.full((2, 12), np.nan))


@settings(max_examples=6, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_evaluate_matches_the_reference_formula(pairs, reference, seed: int) -> None:  # noqa: ANN001
    rng = np.random.default_rng(seed)
    for q in _batches(rng):
        # A few pairs per configuration, as the refinement asks; the base's pairs (R1) included sometimes.
        select = rng.random((len(q), len(pairs))) < 0.05
        select[:, 0] |= rng.random(len(q)) < 0.3
        d, g = pairs.evaluate(q, select)
        assert d.shape == select.shape and g.shape == (*select.shape, 12)
        assert np.all(np.isinf(d[~select])) and np.all(g[~select] == 0.0)
        for t in np.flatnonzero(select.any(axis=1)):
            expected_d, expected_g = reference.gradients(q[t])
            c = select[t]
            overlapping = expected_d[c] < 1e-9
            far = expected_d[c] >= 1e-3  # nearer, GJK's queries differ by up to ~1e-8 m (seed 33180)
            np.testing.assert_allclose(d[t, c][far], expected_d[c][far], rtol=0.0, atol=SAME_ATOL)
            _close(d[t, c][~far], expected_d[c][~far], overlapping[~far], NEAR_CONTACT_ATOL, DEPTH_ATOL)
            # Within a millimetre of contact GJK's witness points, hence the normals, carry up to ~1e-3 of
            # noise between the two formulas' queries (seed 1_251_353_192: a pair 84 um apart, 9e-4 m/rad).
            touching = expected_d[c] < 1e-3
            _close(g[t, c], expected_g[c], touching, GRADIENT_ATOL, DEPTH_GRADIENT_ATOL)
        d_only, none = pairs.evaluate(q, select, gradient=False)
        assert none is None
        # Within a millimetre of contact GJK's two query kinds (with and without the witness points) differ
        # by up to ~1e-8 m (seed 33180: a pair 83 um apart, 1.6e-8 m).
        far = d[select] >= 1e-3
        np.testing.assert_allclose(d_only[select][far], d[select][far], rtol=0.0, atol=SAME_ATOL)
        _close(d_only[select][~far], d[select][~far], d[select][~far] < 1e-9, NEAR_CONTACT_ATOL, DEPTH_ATOL)


def test_evaluate_all_pairs_and_none(pairs, reference) -> None:  # noqa: ANN001
    q = np.random.default_rng(1).uniform(-np.pi, np.pi, (2, 12))
    d, g = pairs.evaluate(q)
    expected = reference.distances(q)
    _close(d, expected, expected < 1e-9, SAME_ATOL, DEPTH_ATOL)
    # Only the joints before a pair's part move it.
    moving = np.array(reference.moving)
    assert np.all(g[:, np.arange(12)[None, :] >= moving[:, None]] == 0.0)
    d, g = pairs.evaluate(q, np.zeros((2, len(pairs)), dtype=bool))
    assert np.all(np.isinf(d)) and np.all(g == 0.0)


@settings(max_examples=4, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_gradients_match_finite_differences(pairs, seed: int) -> None:  # noqa: ANN001
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (3, 12))
    full = pairs.all_distances(q)
    select = (rng.random(full.shape) < 0.2) & (full > 1e-3)
    d, g = pairs.evaluate(q, select)
    for j in range(12):
        e = np.zeros(12)
        e[j] = STEP
        plus, _ = pairs.evaluate(q + e, select, gradient=False)
        minus, _ = pairs.evaluate(q - e, select, gradient=False)
        # A kink (the closest features switch within the step) has no derivative: left out.
        kink = np.abs((plus[select] - d[select]) - (d[select] - minus[select])) / STEP >= FD_ATOL
        numeric = (plus[select] - minus[select]) / (2 * STEP)
        np.testing.assert_allclose(g[select, j][~kink], numeric[~kink], atol=FD_ATOL)


def test_pairs_stored_obstacle_first_give_the_same_gradients(case1, pairs) -> None:  # noqa: ANN001
    # Coal then returns the closest points (obstacle, part): the gradient must still use the part's point.
    ref = case1.reference_model
    geom = pin.GeometryModel()
    for obj in ref.geom.geometryObjects:
        geom.addGeometryObject(obj)
    n_robot = len(ref.part_names)
    for cp in ref.geom.collisionPairs:
        if (cp.first < n_robot) != (cp.second < n_robot):
            geom.addCollisionPair(pin.CollisionPair(int(cp.second), int(cp.first)))

    class Swapped:
        model, part_names, obstacle_names = ref.model, ref.part_names, ref.obstacle_names

    Swapped.geom = geom
    swapped = PairDistances(Swapped, case1.robot)
    assert swapped.pairs == pairs.pairs
    q = np.random.default_rng(2).uniform(-np.pi, np.pi, (3, 12))
    select = np.random.default_rng(3).random((3, len(pairs))) < 0.3
    d, g = pairs.evaluate(q, select)
    d2, g2 = swapped.evaluate(q, select)
    apart = select & (d > 1e-9)
    np.testing.assert_allclose(d2[apart], d[apart], rtol=0.0, atol=SAME_ATOL)
    np.testing.assert_allclose(g2[apart], g[apart], rtol=0.0, atol=GRADIENT_ATOL)
