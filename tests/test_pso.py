"""Tests of taccs.planning.pso (Algorithms A1/A2) and taccs.planning.objectives (Eqs. 8, 11-13, Table 4)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.integrate import quad

from taccs.errors import PlanningError
from taccs.planning.objectives import (
    ENERGY_TERMS,
    ObjectiveSettings,
    f_b1,
    f_b2,
    f_b3,
    f_s,
    get_energy,
    register_energy,
    table4_f,
    table4_metrics,
)
from taccs.planning.pso import PAPER_LAYER1, PAPER_LAYER2, PAPER_SINGLE, PSOSettings, pso_minimize
from taccs.trajectory.motion import Motion
from taccs.trajectory.quintic import min_duration, quintic_velocity, within_limits

OPT_TOL = 1e-3  # distance of the PSO optimum to the known one
LAYER2_REL = 0.005  # the brief: the layer-2 PSO reaches T_min to 0.5 %
EXACT = 1e-12
V_MAX = np.radians(120.0)  # Table 4 limits
A_MAX = np.radians(200.0)
T_MAX = 20.0

PRECISE = PSOSettings(w=0.7, phi=0.15, n_particles=30, tol=1e-10, patience=30, max_iter=2000)


def _sphere(x):
    return np.sum(x**2, axis=1), np.ones(x.shape[0], dtype=bool)


def _rastrigin(x):
    return 10 * x.shape[1] + np.sum(x**2 - 10 * np.cos(2 * np.pi * x), axis=1), np.ones(
        x.shape[0], dtype=bool
    )


# --------------------------------------------------------------------------------------------- test functions
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sphere_reaches_optimum(seed):
    res = pso_minimize(_sphere, [[-5.0, 5.0]] * 5, PRECISE, rng=seed)
    assert res.converged and res.reason == "converged"
    np.testing.assert_allclose(res.x, 0.0, atol=OPT_TOL)
    assert res.f < OPT_TOL**2


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rastrigin_reaches_global_optimum(seed):
    settings = dataclasses.replace(PRECISE, n_particles=40)
    res = pso_minimize(_rastrigin, [[-5.12, 5.12]] * 2, settings, rng=seed)
    np.testing.assert_allclose(res.x, 0.0, atol=OPT_TOL)


def test_shifted_optimum_with_paper_settings():
    target = np.array([1.0, -2.0, 0.5])

    def objective(x):
        return np.sum((x - target) ** 2, axis=1), np.ones(len(x), dtype=bool)

    for settings in (PAPER_LAYER1, PAPER_SINGLE):
        res = pso_minimize(
            objective, [[-3, 3], [-3, 3], [-3, 3]], dataclasses.replace(settings, tol=1e-9), rng=3
        )
        np.testing.assert_allclose(res.x, target, atol=1e-2)


# ---------------------------------------------------------------------------------------------- stopping rule
class _Scripted:
    """Objective whose swarm-wide value at iteration k is script[k] (the same for every particle)."""

    def __init__(self, script, feasible_from: int = 0):
        self.script = list(script)
        self.k = 0
        self.feasible_from = feasible_from

    def __call__(self, x):
        value = self.script[min(self.k, len(self.script) - 1)]
        feasible = np.full(len(x), self.k >= self.feasible_from)
        self.k += 1
        return np.full(len(x), value), feasible


def _settings(**kw):
    base = dict(w=0.8, phi=0.1, n_particles=4, max_iter=200)
    base.update(kw)
    return PSOSettings(**base)


def test_stop_after_fifteen_unchanged_iterations():
    # Iteration 1 sets count = 1 (no previous best); iterations 2..16 bring it to 16 > 15: stop at 16.
    res = pso_minimize(_Scripted([5.0]), [[0, 1]], _settings(), rng=0)
    assert res.converged and res.n_iterations == 16 and res.n_evaluations == 16 * 4


def test_improvement_resets_the_count():
    # A large improvement at iteration 10 resets count to 1; 15 more unchanged iterations: stop at 25.
    script = [5.0] * 9 + [1.0] * 100
    res = pso_minimize(_Scripted(script), [[0, 1]], _settings(), rng=0)
    assert res.n_iterations == 25
    np.testing.assert_array_equal(res.history, [5.0] * 9 + [1.0] * 16)


def test_improvement_equal_to_tol_counts_as_unchanged():
    # Steps of exactly tol (0.25 is exact in binary): f_g,k-1 - f_g,k <= tol counts (Algorithm A1 line 30).
    script = [100.0 - 0.25 * k for k in range(100)]
    res = pso_minimize(_Scripted(script), [[0, 1]], _settings(tol=0.25), rng=0)
    assert res.n_iterations == 16
    # Steps just above tol never stop the run: the cap does.
    script = [100.0 - 0.26 * k for k in range(300)]
    res = pso_minimize(_Scripted(script), [[0, 1]], _settings(tol=0.25, max_iter=50), rng=0)
    assert not res.converged and res.reason == "max_iter" and res.n_iterations == 50


def test_default_tolerance_and_patience():
    script = [10.0 - 0.002 * k for k in range(20)] + [9.9595] * 100
    res = pso_minimize(_Scripted(script), [[0, 1]], _settings(tol=1e-3, patience=15), rng=0)
    # Iterations 2..20 improve by 0.002 > tol and iteration 21 by 0.0025 (count = 1), then 15 unchanged ones.
    assert res.n_iterations == 21 + 15


def test_no_count_while_nothing_is_feasible():
    # Infeasible for 20 iterations: count stays 1; feasible from iteration 21: stops at 21 + 15 = 36.
    res = pso_minimize(_Scripted([3.0], feasible_from=20), [[0, 1]], _settings(), rng=0)
    assert res.n_iterations == 36
    assert np.all(np.isinf(res.history[:20])) and np.all(res.history[20:] == 3.0)


def test_never_feasible_raises_after_the_cap():
    with pytest.raises(PlanningError, match="no feasible particle in 30 iterations") as info:
        pso_minimize(_Scripted([1.0], feasible_from=10**9), [[0, 1]], _settings(max_iter=30), rng=0)
    assert info.value.constraint == "feasibility"


# ------------------------------------------------------------------------------------------------ feasibility
def test_only_feasible_particles_become_best():
    """Constraint x0 >= 1 on a sphere: optimum (1, 0, 0); infeasible values (even -inf, nan) are ignored."""
    seen = []

    def objective(x):
        feasible = x[:, 0] >= 1.0
        values = np.sum(x**2, axis=1)
        values[~feasible] = np.where(np.arange((~feasible).sum()) % 2, -np.inf, np.nan)
        seen.append((x.copy(), feasible.copy()))
        return values, feasible

    res = pso_minimize(objective, [[-3, 3]] * 3, PRECISE, rng=5)
    assert res.x[0] >= 1.0
    np.testing.assert_allclose(res.x, [1.0, 0.0, 0.0], atol=OPT_TOL)
    assert any((~f).any() for _, f in seen[1:])  # infeasible particles keep flying
    for x, _ in seen:
        assert np.all((x >= -3) & (x <= 3))


def test_history_monotone_and_lengths():
    res = pso_minimize(_rastrigin, [[-5.12, 5.12]] * 3, PAPER_LAYER1, rng=11)
    assert res.history.shape == (res.n_iterations,)
    assert np.all(np.diff(res.history) <= 0.0)
    assert res.history[-1] == res.f
    assert res.n_evaluations == res.n_iterations * PAPER_LAYER1.n_particles


def test_reproducible_with_seed_and_generator():
    a = pso_minimize(_rastrigin, [[-5.12, 5.12]] * 3, PAPER_LAYER1, rng=42)
    b = pso_minimize(_rastrigin, [[-5.12, 5.12]] * 3, PAPER_LAYER1, rng=np.random.default_rng(42))
    c = pso_minimize(_rastrigin, [[-5.12, 5.12]] * 3, PAPER_LAYER1, rng=43)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.history, b.history)
    assert not np.array_equal(a.history, c.history)


def test_initial_points_and_info_payload():
    def objective(x):
        values = np.sum((x - 0.25) ** 2, axis=1)
        return values, np.ones(len(x), dtype=bool), {"row": np.arange(len(x)), "x": x.copy()}

    res = pso_minimize(objective, [[-1, 1]] * 2, PAPER_LAYER1, rng=0, initial=[[0.25, 0.25]])
    assert res.history[0] == 0.0 and res.f == 0.0
    np.testing.assert_array_equal(res.info["x"], res.x)
    with pytest.raises(ValueError, match="outside the bounds"):
        pso_minimize(objective, [[-1, 1]] * 2, PAPER_LAYER1, rng=0, initial=[[2.0, 0.0]])
    with pytest.raises(ValueError, match="k <= N_p"):
        pso_minimize(objective, [[-1, 1]] * 2, PAPER_LAYER1, rng=0, initial=np.zeros((16, 2)))


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="bounds"):
        pso_minimize(_sphere, [[1.0, 0.0]], PAPER_LAYER1)
    with pytest.raises(ValueError, match="shape"):
        pso_minimize(lambda x: (np.zeros(3), np.ones(3, bool)), [[0, 1]], PAPER_LAYER1)
    with pytest.raises(ValueError, match="not finite"):
        pso_minimize(lambda x: (np.full(len(x), np.nan), np.ones(len(x), bool)), [[0, 1]], PAPER_LAYER1)
    with pytest.raises(ValueError, match="n_particles"):
        PSOSettings(n_particles=0)


# ------------------------------------------------------------------------------------------- layer 2 (Eq. 12)
def _random_stroke(rng):
    qs, qe = rng.uniform(-np.pi, np.pi, 6), rng.uniform(-np.pi, np.pi, 6)
    return qs, qe, float(min_duration(qs, qe, V_MAX, A_MAX))


def _layer2_objective(qs, qe, t_min, settings):
    def objective(x):
        T = x[:, 0]
        return f_b2(qs, qe, T, settings), T >= t_min

    return objective


@pytest.mark.parametrize("seed", range(10))
def test_layer2_reaches_t_min_with_paper_settings(seed):
    """Eq. 12 with "path" energy: the optimum is T_min.

    The T bounds start at the closed-form T_min (the paper limits every variable's range as much as possible);
    feasibility is the planner's full check of the velocity / acceleration limits (closed-form peaks).
    """
    rng = np.random.default_rng(100 + seed)
    qs, qe, t_min = _random_stroke(rng)

    def objective(x):
        T = x[:, 0]
        ok = within_limits(
            np.broadcast_to(qs, (len(T), 6)), np.broadcast_to(qe, (len(T), 6)), T, V_MAX, A_MAX
        )
        return f_b2(qs, qe, T), ok

    res = pso_minimize(objective, [[t_min, T_MAX]], PAPER_LAYER2, rng=seed)
    assert res.converged
    assert t_min <= res.x[0] <= t_min * (1 + LAYER2_REL)


@pytest.mark.parametrize("seed", range(5))
def test_layer2_from_zero_lower_bound(seed):
    """Bounds [0, T_max]: a feasible T >= T_min; with T_min injected as a known point, exactly T_min."""
    rng = np.random.default_rng(200 + seed)
    qs, qe, t_min = _random_stroke(rng)
    objective = _layer2_objective(qs, qe, t_min, ObjectiveSettings())
    res = pso_minimize(objective, [[0.0, T_MAX]], PAPER_LAYER2, rng=seed)
    assert res.x[0] >= t_min
    res = pso_minimize(objective, [[0.0, T_MAX]], PAPER_LAYER2, rng=seed, initial=[[t_min]])
    assert res.x[0] == pytest.approx(t_min, rel=EXACT)


def test_layer2_effort_energy_interior_optimum():
    """ "effort" energy, f = w1 T + w2 w' (10/7) sum d^2 / T: optimum T* = sqrt(w2 w' (10/7) sum d^2 / w1)."""
    qs, qe = np.zeros(6), np.array([0.5, -0.3, 0.2, 0.1, 0.0, 0.4])
    settings = ObjectiveSettings(energy="effort", w_prime=10.0)
    t_min = float(min_duration(qs, qe, V_MAX, A_MAX))
    t_star = np.sqrt(0.5 * 10.0 * (10 / 7) * np.sum((qe - qs) ** 2) / 0.5)
    assert t_star > t_min
    res = pso_minimize(_layer2_objective(qs, qe, t_min, settings), [[t_min, T_MAX]], PAPER_LAYER2, rng=1)
    f_star = f_b2(qs, qe, t_star, settings)
    assert res.f == pytest.approx(float(f_star), abs=2e-3)


# ------------------------------------------------------------------------------------------------ objectives
def test_eq11_and_default_weights():
    rng = np.random.default_rng(7)
    a1, a2 = rng.normal(size=(8, 6)), rng.normal(size=(8, 6))
    np.testing.assert_allclose(f_b1(a1, a2), np.linalg.norm(np.hstack([a1, a2]), axis=1), rtol=EXACT)
    s = ObjectiveSettings()
    assert (s.w1, s.w2, s.w_prime, s.energy) == (0.5, 0.5, 1.0, "path")


def test_eq8_equals_sum_of_eqs12_13_and_swarm_vectorisation():
    rng = np.random.default_rng(8)
    q1s, q1e, q2s, q2e = (rng.uniform(-3, 3, (5, 6)) for _ in range(4))
    t1, t2 = rng.uniform(1, 5, 5), rng.uniform(1, 5, 5)
    for energy in ("path", "effort"):
        st = ObjectiveSettings(w1=0.3, w2=0.7, w_prime=2.0, energy=energy)
        total = f_s(q1s, q1e, q2s, q2e, t1, t2, st)
        assert total.shape == (5,)
        np.testing.assert_allclose(total, f_b2(q1s, q1e, t1, st) + f_b3(q2s, q2e, t2, st), rtol=EXACT)
        for k in range(5):
            assert f_s(q1s[k], q1e[k], q2s[k], q2e[k], t1[k], t2[k], st) == pytest.approx(total[k], rel=EXACT)
    path = np.abs(q1e - q1s).sum(1) + np.abs(q2e - q2s).sum(1)
    np.testing.assert_allclose(f_s(q1s, q1e, q2s, q2e, t1, t2), 0.5 * (t1 + t2) + 0.5 * path, rtol=EXACT)


def test_effort_energy_matches_quadrature():
    qs, qe, T = np.zeros(6), np.array([0.4, -1.0, 0.3, 0.0, 2.0, -0.5]), 3.3
    ref = sum(
        quad(lambda t, i=i: quintic_velocity(qs, qe, T, t)[i] ** 2, 0.0, T, epsabs=1e-14)[0] for i in range(6)
    )
    assert get_energy("effort")(qs, qe, np.asarray(T)) == pytest.approx(ref, rel=1e-9)


def test_energy_registry():
    def squared_path(theta_s, theta_e, duration):
        return np.sum((theta_e - theta_s) ** 2, axis=-1) + 0.0 * duration

    register_energy("test_squared_path", squared_path)
    try:
        st = ObjectiveSettings(energy="test_squared_path", w1=0.0, w2=1.0)
        assert f_b2(np.zeros(6), np.ones(6), 2.0, st) == pytest.approx(6.0)
        with pytest.raises(ValueError, match="exists"):
            register_energy("test_squared_path", squared_path)
    finally:
        ENERGY_TERMS.pop("test_squared_path")
    with pytest.raises(ValueError, match=r"unknown energy term 'nope'; known: \['effort', 'path'\]"):
        ObjectiveSettings(energy="nope")
    with pytest.raises(ValueError, match="w1"):
        ObjectiveSettings(w1=-1.0)


def test_table4_f_and_metrics():
    # Table 4, bi-layer case 1 and case 2: F = T + Path.
    assert table4_f(4.67, 9.82) == pytest.approx(14.49)
    assert table4_f(4.21, 11.37) == pytest.approx(15.58)
    rng = np.random.default_rng(9)
    m = Motion.two_arm(rng.uniform(-2, 2, 12), rng.uniform(-2, 2, 12), 2.0, 3.0)
    met = table4_metrics(m)
    assert met.total_time == 5.0 and met.f == pytest.approx(5.0 + met.path)
    dense = m.sample(np.linspace(0.0, 5.0, 200_001))
    assert met.v_max == pytest.approx(np.abs(dense.v).max(), rel=1e-6)
    assert met.a_max == pytest.approx(np.abs(dense.a).max(), rel=1e-6)
    assert met.v_max_deg == pytest.approx(np.degrees(met.v_max))
