"""Frozen settings of the planners: PSO layers, objective, search, refinement, certification.

They are built once at the edge (a case file's ``pso`` and ``objective`` sections, plus defaults) into one
:class:`PlannerConfig` and passed down; the algorithms never read a file. Every field has the paper's value
where the paper gives one (Section 5) and a documented default otherwise (docs/decisions.md).
"""

from __future__ import annotations

import dataclasses
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from taccs.trajectory.energy import EnergyTerm, get_energy

__all__ = [
    "DEFAULT_METHOD",
    "METHOD_NAMES",
    "CertificationSettings",
    "ObjectiveSettings",
    "PAPER_LAYER1",
    "PAPER_LAYER2",
    "PAPER_SINGLE",
    "PSO_LAYERS",
    "PSOSettings",
    "PlannerConfig",
    "RefineSettings",
    "SearchSettings",
    "ViaPointSettings",
]


@dataclass(frozen=True)
class ObjectiveSettings:
    """Weights of Eqs. 8, 12, 13 and the energy term used in them.

    Attributes:
        w1: weight of the motion time (the paper: w1 + w2 = 1; not enforced).
        w2: weight of the energy term.
        w_prime: w', the scale factor that brings the energy term to the magnitude of the time term.
        energy: name of the energy term in :data:`ENERGY_TERMS` ("path" or "effort" built in).
    """

    w1: float = 0.5
    w2: float = 0.5
    w_prime: float = 1.0
    energy: str = "path"

    def __post_init__(self) -> None:
        for name in ("w1", "w2", "w_prime"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0.0:
                raise ValueError(f"ObjectiveSettings.{name} must be finite and >= 0, got {value}")
        get_energy(self.energy)

    def energy_term(self) -> EnergyTerm:
        """The callable of :attr:`energy`."""
        return get_energy(self.energy)


@dataclass(frozen=True)
class PSOSettings:
    """Settings of one PSO run.

    Attributes:
        w: inertia weight omega.
        phi: ratio of each variable's maximum flying velocity to its search range (Section 4: 0.1 to 0.2).
        n_particles: swarm size N_p.
        c1: cognitive coefficient (not given in the paper; default 2.0).
        c2: social coefficient (not given in the paper; default 2.0).
        tol: improvement of the global best regarded as "no change" (Algorithm A1 line 30: 0.001).
        patience: number of successive "no change" iterations that stops the run (15).
        max_iter: cap on the number of iterations (swarm evaluations).
    """

    w: float = 0.8
    phi: float = 0.15
    n_particles: int = 15
    c1: float = 2.0
    c2: float = 2.0
    tol: float = 1e-3
    patience: int = 15
    max_iter: int = 1000

    def __post_init__(self) -> None:
        for name in ("w", "phi", "c1", "c2", "tol"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0.0:
                raise ValueError(f"PSOSettings.{name} must be finite and >= 0, got {value}")
        if self.phi <= 0.0:
            raise ValueError(f"PSOSettings.phi must be > 0, got {self.phi}")
        for name in ("n_particles", "patience", "max_iter"):
            value = getattr(self, name)
            if int(value) != value or value < 1:
                raise ValueError(f"PSOSettings.{name} must be an integer >= 1, got {value}")


#: Best settings of Section 5 for layer 1 of the bi-layer optimisation (Eq. 11).
PAPER_LAYER1 = PSOSettings(w=0.8, phi=0.15, n_particles=15)
#: Best settings of Section 5 for layer 2 (Eqs. 12, 13).
PAPER_LAYER2 = PSOSettings(w=1.2, phi=0.15, n_particles=10)
#: Best settings of Section 5 for the single optimisation (Eq. 8).
PAPER_SINGLE = PSOSettings(w=0.8, phi=0.10, n_particles=10)
#: The planning methods, by name: the default (the minimum of Eq. 8), then Algorithms A2 and A1, then motions
#: through via-points (taccs.planning.viapoints).
METHOD_NAMES = ("direct", "bilayer", "single", "viapoints")
#: The method used when none is named.
DEFAULT_METHOD = "direct"
#: The PSO layers a configuration holds.
PSO_LAYERS = ("layer1", "layer2", "single")


def _check(
    cls_name: str, name: str, value: float, low: float, *, integer: bool = False, strict: bool = False
):
    """Raise ValueError naming ``cls_name.name`` unless ``value`` is finite and >= (or >) ``low``."""
    bad = not np.isfinite(value) or value < low or (strict and value == low)
    if integer:
        bad = bad or int(value) != value
    if bad:
        kind = "an integer" if integer else "a finite number"
        raise ValueError(f"{cls_name}.{name} must be {kind} {'>' if strict else '>='} {low:g}, got {value!r}")


@dataclass(frozen=True)
class SearchSettings:
    """How the candidate targets are found (the screen and the starts of the local refinements).

    Attributes:
        samples: frame-2 poses of the first screen (a scrambled Sobol sequence over the bounds box, seeded).
        max_samples: the screen doubles its sample count up to this when it finds no candidate whose sampled
            motion is clear (narrow free approaches); beyond it the planner reports that no motion was found.
        starts: the IK branch pairs whose best screened candidates start the local refinements.
        starts_per_branch: at most this many starts per IK branch pair (from different parts of the box).
        screen_samples: path samples per segment of the screen's sampled clearance (not a certificate).
        exact_samples: path samples per segment at which a start must also be clear for Coal's exact
            distances (the envelope's DI may exceed the true distance by h/2); 0: no such check (the
            refinement then restores the clearance of a start that lacks it).
        max_constrained: at most this many refinements with the clearance constraints per search (they cost
            about 0.1-1 s each; the kinematic ones a few ms).
        hops: perturbation restarts from the best certified target when its clearance constraints are active
            (:func:`taccs.planning.basins.hopped`, after the rescreen) stop after this many in a row found
            nothing better (and after four times as many in all); 0: none.
        constrained_per_basin: a kinematic optimum whose motion collides is refined again with the clearance
            constraints from up to this many of the starts that lead to it (their constrained optima differ),
            alternately the lowest clear start and the lowest colliding one.
        pushes: at most this many kinematic optima whose motions collide by little (0.15 m beyond the
            threshold at most) are also pushed out of the collision themselves, best first, each from the
            clearest point of its self-motions (an obstacle across the optimal sweep often leaves the
            constrained optimum just beside the kinematic one).
        margin: the refinements ask for the exact clearance >= DI_thred + margin at their samples [m], so
            that the certificate between samples has room; a plan whose clearance constraint is active ends
            within about this much of the threshold.
        rescreen_samples: where the clearance costs something at the certified target (it is above the least
            kinematic optimum found), the search (every method's refinement) runs once more from a fresh
            screen of this many frame-2 poses and keeps the better target: obstacles leave the optimum in a
            thin part of the feasible set that a first screen of ``samples`` poses often misses. 0: never.
        rescreens: at most this many such screens; the next one runs while the last one's target differs
            from the best so far by more than ``agree`` (a fraction of it): two rounds that end in different
            basins say that the basins' attraction is a matter of the starts.
        agree: see ``rescreens`` (0.001: 0.1 %).
        sweep_starts: after the rescreens, where the clearance still costs something, up to this many
            sampled-clear targets of the certified target's IK branch pairs (with the pairs that meet it
            near a singularity), spread over a fresh screen's box, are refined with the clearance
            constraints, in rounds while they improve (:func:`taccs.planning.basins.pair_sweep`); 0: none.
        tighten: where the clearance constraint is active at the search's result (its motion comes within
            twice ``margin`` of the threshold), it is refined once more asking for this fraction of ``margin``
            and kept if that is certified and lower (:func:`taccs.planning.certified.tightened`); 0: never.
            ``margin`` leaves the certificate room, and where the clearance decides the optimum every
            millimetre asked costs: on scene C, F falls by 0.27 % from a 1 mm margin to 0.1 mm.
        settled_sweep: the sweep and the hops run also where the first rescreen round agreed with the first
            round (within ``agree``); False: only where some round ended in another basin, or the rescreens
            did not run: faster, and two first rounds that agree have mostly found the basin the sweep and
            the hops would, but not always (:attr:`PlannerConfig.layer1_search`).
        diagnose: when the screen finds no start, sample reachable targets for their clearance at the target
            itself, so that the failure tells an enclosed task pose from blocked motions (about 0.3 s);
            False for a caller that discards the failure (the via-point method's straight attempt).
    """

    samples: int = 4096
    max_samples: int = 65536
    starts: int = 12
    starts_per_branch: int = 3
    screen_samples: int = 9
    exact_samples: int = 0
    max_constrained: int = 12
    hops: int = 6
    constrained_per_basin: int = 6
    pushes: int = 6
    margin: float = 0.001
    rescreen_samples: int = 16384
    rescreens: int = 3
    agree: float = 0.001
    sweep_starts: int = 8
    tighten: float = 0.1
    settled_sweep: bool = True
    diagnose: bool = True

    def __post_init__(self) -> None:
        names = (
            "samples",
            "max_samples",
            "starts",
            "starts_per_branch",
            "constrained_per_basin",
            "max_constrained",
        )
        for name in names:
            _check("SearchSettings", name, getattr(self, name), 1, integer=True)
        _check("SearchSettings", "screen_samples", self.screen_samples, 2, integer=True)
        _check("SearchSettings", "hops", self.hops, 0, integer=True)
        _check("SearchSettings", "pushes", self.pushes, 0, integer=True)
        _check("SearchSettings", "rescreen_samples", self.rescreen_samples, 0, integer=True)
        _check("SearchSettings", "rescreens", self.rescreens, 1, integer=True)
        _check("SearchSettings", "agree", self.agree, 0.0)
        _check("SearchSettings", "sweep_starts", self.sweep_starts, 0, integer=True)
        for name in ("settled_sweep", "diagnose"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"SearchSettings.{name} must be true or false, got {getattr(self, name)!r}")
        if self.exact_samples != 0:
            _check("SearchSettings", "exact_samples", self.exact_samples, 2, integer=True)
        _check("SearchSettings", "margin", self.margin, 0.0)
        _check("SearchSettings", "tighten", self.tighten, 0.0)
        if self.tighten >= 1.0:
            raise ValueError(f"SearchSettings.tighten must be < 1 (a fraction of margin), got {self.tighten}")
        if self.max_samples < self.samples:
            raise ValueError(
                f"SearchSettings.max_samples ({self.max_samples}) must be >= samples ({self.samples})"
            )


@dataclass(frozen=True)
class RefineSettings:
    """The local refinement in joint space (SLSQP on the 12 target joints with the FK equality).

    Attributes:
        max_iter: SLSQP iterations of one refinement.
        ftol: SLSQP's tolerance on the objective.
        constraint_samples: path samples per segment at which clearance constraints are imposed first.
        activation: robot-obstacle pairs closer than DI_thred + activation at a sample become constraints [m].
        rounds: solves of the constrained refinement (trust-region steps) at most.
        trust_radius: initial trust region of the constrained refinement, per joint [rad].
        ftol_outer: the constrained refinement stops when a step gains less than this.
    """

    max_iter: int = 200
    ftol: float = 1e-10
    constraint_samples: int = 17
    activation: float = 0.05
    rounds: int = 30
    trust_radius: float = 0.25
    ftol_outer: float = 1e-7

    def __post_init__(self) -> None:
        _check("RefineSettings", "max_iter", self.max_iter, 1, integer=True)
        _check("RefineSettings", "ftol", self.ftol, 0.0, strict=True)
        _check("RefineSettings", "constraint_samples", self.constraint_samples, 2, integer=True)
        _check("RefineSettings", "activation", self.activation, 0.0, strict=True)
        _check("RefineSettings", "rounds", self.rounds, 1, integer=True)
        _check("RefineSettings", "trust_radius", self.trust_radius, 0.0, strict=True)
        _check("RefineSettings", "ftol_outer", self.ftol_outer, 0.0)


@dataclass(frozen=True)
class CertificationSettings:
    """How a motion is certified collision-free for the true shapes (:mod:`taccs.planning.certification`).

    Attributes:
        initial_samples: samples per segment the bisection starts from.
        min_width: shortest path-parameter interval the bisection may create before it gives up.
        report_tol: the reported certified minimum is refined to within this of the sampled minimum [m].
        max_samples: cap on the samples of one segment's certification.
        exact_near: where the envelope's lower bound is within this of the threshold, Coal's exact distance
            (minus ``exact_tolerance``) is used as the lower bound instead, which is tighter by up to h/2 [m].
        exact_tolerance: Coal's distance accuracy subtracted from its exact distances [m].
        exact_samples: samples per segment of the final Coal re-check.
        check_self: certify the distance between non-adjacent robot links too.
        self_threshold: least allowed distance between them [m].
        self_samples: initial samples per segment of the self-distance certification.
    """

    initial_samples: int = 33
    min_width: float = 1e-6
    report_tol: float = 5e-3
    max_samples: int = 20000
    exact_near: float = 0.03
    exact_tolerance: float = 1e-6
    exact_samples: int = 101
    check_self: bool = True
    self_threshold: float = 0.0
    self_samples: int = 17

    def __post_init__(self) -> None:
        for name in ("initial_samples", "self_samples", "exact_samples"):
            _check("CertificationSettings", name, getattr(self, name), 2, integer=True)
        _check("CertificationSettings", "max_samples", self.max_samples, 2, integer=True)
        for name in ("min_width", "report_tol", "exact_near", "exact_tolerance", "self_threshold"):
            _check("CertificationSettings", name, getattr(self, name), 0.0)


#: Optimal planners the via-point method can use after RRT-Connect (OMPL's names, lower case).
VIAPOINT_PLANNERS = ("bitstar", "rrtstar", "informedrrtstar")


@dataclass(frozen=True)
class ViaPointSettings:
    """Motions through via-points (:mod:`taccs.planning.viapoints`; docs/decisions.md, Motions through
    via-points).

    Attributes:
        targets: the best this many targets (clear at the target and the hand-over) get a path search at a
            time.
        spare_targets: this many next-best targets replace those whose search fails.
        target_samples: frame-2 poses screened for those targets.
        runs: RRT-Connect runs per arm and target until it has a path (each seeded, with its own budget).
        run_checks: an RRT-Connect run's budget in state and edge checks (work, not wall time: reproducible).
        feasibility_time: a run's wall-time cap [s] (a safety; runs stop at their first path).
        restarts: further runs per arm and target once it has a path; the lowest F after shortening is kept.
        extra_runs: once a whole motion is found, at most this many more runs in all (over the targets).
        optimize_time: the optimal planner's wall-time budget per arm and target after the RRT-Connect
            runs [s] (0: none, the default; a wall-time budget is not reproducible).
        planner: the optimal planner, one of :data:`VIAPOINT_PLANNERS` (path-length objective).
        range: longest edge the planners add at once [rad].
        box_margin: the RRT-Connect runs sample the joint box around the arm's start and goal widened by this
            on each side [rad] (within the joint ranges); one more run over the whole ranges if they fail.
        edge_samples: least samples an edge's certificate starts from.
        edge_step: an edge's certificate starts from samples between which no robot point moves more than
            this [m] (all evaluated in one batched call; it bisects where needed).
        shortcut_iterations: random partial shortcuts tried per path
            (:mod:`taccs.planning.viapoints.shortcut`).
        time_budget: no OMPL run starts after this wall time of the via-point search [s] (counted from the
            target screen, after the straight motion; a safety cap; results are reproducible when it does
            not bind). 60 s: at 20 s it bound on a slower machine (deck + wall and tunnel, seed 4 each: no
            path after 7-8 runs; both found one in 41-44 s of CPU with 60 s).
        straight: the straight motion (the default method's, one screen round) and the via-point search:
            ``"auto"`` (default) plans the straight motion first and returns it at once when the clearance
            costs at most ``via_above`` of its objective; when it costs more, or no straight motion was
            found, it also searches via-points and returns the better. ``"always"``: both, the better
            returned; ``"never"``: via-points only (an arm whose screened straight edge is free still moves
            straight).
        via_above: with ``straight="auto"``, the via-points are searched when the straight motion's Eq. 8
            value exceeds the lowest kinematic optimum the default method saw (no clearance constraints) by
            more than this fraction of it (the clearance's cost; 0.05: 5 %). A motion through via-points
            is never better than the straight motion to its own target, so below this the search could
            gain little more than this fraction.
        straight_hops: the straight motion's budget of perturbation restarts (the default method's
            ``SearchSettings.hops``, which this method's straight planning uses in place of the search's):
            hops stop after this many in a row found nothing better; 0 (default): none. Hops polish a
            straight motion whose clearance constraints are active, which is where the via-points are
            searched as well; on ``viapoint_deck`` they gained under 0.05 % of F at 6-13 s per seed (on
            ``viapoint_high_deck`` 10-15 % on 2 of 10 seeds; docs/decisions.md, Straight or via-points).
    """

    targets: int = 4
    spare_targets: int = 4
    target_samples: int = 1024
    runs: int = 3
    run_checks: int = 2000
    feasibility_time: float = 5.0
    restarts: int = 1
    extra_runs: int = 1
    optimize_time: float = 0.0
    planner: str = "bitstar"
    range: float = 0.5
    box_margin: float = 2.0
    edge_samples: int = 3
    edge_step: float = 0.05
    shortcut_iterations: int = 150
    time_budget: float = 60.0
    straight: str = "auto"
    via_above: float = 0.05
    straight_hops: int = 0

    def __post_init__(self) -> None:
        if isinstance(self.straight, bool):  # plans written before "auto" recorded a bool
            object.__setattr__(self, "straight", "always" if self.straight else "never")
        _check("ViaPointSettings", "targets", self.targets, 1, integer=True)
        _check("ViaPointSettings", "spare_targets", self.spare_targets, 0, integer=True)
        _check("ViaPointSettings", "target_samples", self.target_samples, 1, integer=True)
        _check("ViaPointSettings", "feasibility_time", self.feasibility_time, 0.0, strict=True)
        _check("ViaPointSettings", "restarts", self.restarts, 0, integer=True)
        _check("ViaPointSettings", "runs", self.runs, 1, integer=True)
        _check("ViaPointSettings", "extra_runs", self.extra_runs, 0, integer=True)
        _check("ViaPointSettings", "run_checks", self.run_checks, 1, integer=True)
        _check("ViaPointSettings", "optimize_time", self.optimize_time, 0.0)
        _check("ViaPointSettings", "range", self.range, 0.0, strict=True)
        _check("ViaPointSettings", "box_margin", self.box_margin, 0.0)
        _check("ViaPointSettings", "edge_samples", self.edge_samples, 2, integer=True)
        _check("ViaPointSettings", "edge_step", self.edge_step, 0.0, strict=True)
        _check("ViaPointSettings", "shortcut_iterations", self.shortcut_iterations, 0, integer=True)
        _check("ViaPointSettings", "time_budget", self.time_budget, 0.0, strict=True)
        _check("ViaPointSettings", "straight_hops", self.straight_hops, 0, integer=True)
        if self.planner not in VIAPOINT_PLANNERS:
            raise ValueError(
                f"ViaPointSettings.planner must be one of {', '.join(VIAPOINT_PLANNERS)}, "
                f"got {self.planner!r}"
            )
        va = self.via_above
        if isinstance(va, bool) or not isinstance(va, numbers.Real) or not np.isfinite(va) or va < 0.0:
            raise ValueError(
                "ViaPointSettings.via_above must be a finite number >= 0 (the clearance's cost, a fraction "
                f"of the kinematic optimum's objective, above which via-points are searched), got {va!r}"
            )
        if self.straight not in VIAPOINT_STRAIGHT:
            raise ValueError(
                f"ViaPointSettings.straight must be one of {', '.join(VIAPOINT_STRAIGHT)}, "
                f"got {self.straight!r}"
            )


#: When the via-point method lets the default method's straight motion compete (ViaPointSettings.straight).
VIAPOINT_STRAIGHT = ("auto", "always", "never")


def _frozen_pso(pso: Mapping[str, Any]) -> Mapping[str, PSOSettings]:
    out = {}
    for layer in PSO_LAYERS:
        value = pso.get(
            layer, {"layer1": PAPER_LAYER1, "layer2": PAPER_LAYER2, "single": PAPER_SINGLE}[layer]
        )
        out[layer] = value if isinstance(value, PSOSettings) else PSOSettings(**value)
    unknown = sorted(set(pso) - set(PSO_LAYERS))
    if unknown:
        raise ValueError(f"PlannerConfig.pso: unknown layer(s) {unknown}; known: {', '.join(PSO_LAYERS)}")
    return MappingProxyType(out)


def _paper_methods_search(**changes: Any) -> SearchSettings:
    """The default search budget of the bi-layer's refinement of layer 1 (``layer1_search``), with
    ``changes``."""
    return SearchSettings(
        **{"max_constrained": 6, "constrained_per_basin": 3, "hops": 3, "pushes": 2, **changes}
    )


@dataclass(frozen=True)
class PlannerConfig:
    """Everything a planner needs beyond the problem: PSO layers, objective, search, refinement, certificate.

    Attributes:
        pso: PSO settings per layer (``layer1``, ``layer2`` of Algorithm A2, ``single`` of Algorithm A1).
        objective: weights and energy term of Eqs. 8, 12, 13.
        search: the screen and the starts of the refinements.
        refine: the joint-space refinement.
        certification: the certificate of a returned motion.
        viapoints: motions through via-points (method ``"viapoints"``).
        polish_search: the budget of single's refinement: by default the default method's (``search``'s).
            Until session 12 it was smaller (6 refinements with the clearance per search, 3 per blocked
            kinematic optimum, 3 hops, 2 pushes: the paper's methods already spent time in their swarms); on
            scene D, a scene drawn at random, that left single at +4.3 % on 3 of 4 seeds, where the default
            budget reaches the optimum on all four (the refinements with the clearance decide it).
        layer1_search: the bi-layer's (Eq. 11): a smaller budget (6 refinements with the clearance per
            search, 3 per blocked kinematic optimum, 3 hops, 2 pushes) with ``settled_sweep`` False:
            the pair sweep and hops run only where a rescreen round ended in another basin than the first
            round. On cases 1-2 and scenes A-B the sweep and the hops never changed f_b1 by more than
            0.005 % and cost 40-60 % of case 1's time. On scene C the searches whose first two rounds agree
            often end at 3.0015 (+2.2 %), and a sweep (1 start in 8 reaches the optimum 2.9358) did not
            rescue all of them (3 of 26 seeds with 12 starts a round); the start at the Eq. 8 optimum does
            (``layer1_from_eq8``).
        polish: the paper's methods refine their PSO result (a deviation from Algorithms A1 and A2; False
            returns the PSO's result as the paper does, still certified).
        layer1_from_eq8: with ``polish``, the bi-layer's refinement also starts from the default method's
            Eq. 8 optimum (its search, with ``search``; :func:`taccs.planning.direct.eq8_search`). From the
            start q = 0 of the shipped cases, Eq. 11 is the 2-norm of the target angles and Eq. 8's energy
            their 1-norm, so the two optima lie on the same piece of the feasible set where obstacles cut it
            into pieces: on scene C about 1 in 8 of the sweep's starts reaches the Eq. 11 optimum 2.9358,
            and the Eq. 8 optimum (reached on every seed) reached it on every seed tried.
        max_restarts: bi-layer: times layer 1 is re-run when the global judgement fails.
        single_t_lower: single: lower bound of T_A1 and T_A2 in the PSO's search box [s].
        seeded_swarm: single and bi-layer layer 1: fraction of the swarm started at the screen's best
            targets (0: all uniformly at random, as Algorithms A1 and A2).
    """

    pso: Mapping[str, PSOSettings] = field(default_factory=dict)
    objective: ObjectiveSettings = field(default_factory=lambda: ObjectiveSettings())
    search: SearchSettings = field(default_factory=SearchSettings)
    refine: RefineSettings = field(default_factory=RefineSettings)
    certification: CertificationSettings = field(default_factory=CertificationSettings)
    viapoints: ViaPointSettings = field(default_factory=ViaPointSettings)
    polish_search: SearchSettings = field(default_factory=SearchSettings)
    layer1_search: SearchSettings = field(default_factory=lambda: _paper_methods_search(settled_sweep=False))
    polish: bool = True
    layer1_from_eq8: bool = True
    max_restarts: int = 5
    single_t_lower: float = 0.05
    seeded_swarm: float = 0.5

    def __post_init__(self) -> None:
        object.__setattr__(self, "pso", _frozen_pso(dict(self.pso)))
        _check("PlannerConfig", "max_restarts", self.max_restarts, 0, integer=True)
        _check("PlannerConfig", "single_t_lower", self.single_t_lower, 0.0, strict=True)
        _check("PlannerConfig", "seeded_swarm", self.seeded_swarm, 0.0)
        if self.seeded_swarm > 1.0:
            raise ValueError(f"PlannerConfig.seeded_swarm must be in [0, 1], got {self.seeded_swarm}")

    def replace(self, **changes: Any) -> PlannerConfig:
        """A copy with some fields replaced, e.g. ``config.replace(polish=False)``."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Plain nested data (for the plan JSON)."""
        return {
            "pso": {k: dataclasses.asdict(v) for k, v in self.pso.items()},
            "objective": dataclasses.asdict(self.objective),
            "search": dataclasses.asdict(self.search),
            "refine": dataclasses.asdict(self.refine),
            "certification": dataclasses.asdict(self.certification),
            "viapoints": dataclasses.asdict(self.viapoints),
            "polish_search": dataclasses.asdict(self.polish_search),
            "layer1_search": dataclasses.asdict(self.layer1_search),
            "polish": self.polish,
            "layer1_from_eq8": self.layer1_from_eq8,
            "max_restarts": self.max_restarts,
            "single_t_lower": self.single_t_lower,
            "seeded_swarm": self.seeded_swarm,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> PlannerConfig:
        """Inverse of :meth:`to_dict` (missing sections take their defaults)."""
        d = dict(d)
        return cls(
            pso=d.get("pso", {}),
            objective=ObjectiveSettings(**d.get("objective", {})),
            search=SearchSettings(**d.get("search", {})),
            refine=RefineSettings(**d.get("refine", {})),
            certification=CertificationSettings(**d.get("certification", {})),
            polish_search=SearchSettings(**d["polish_search"])
            if "polish_search" in d
            else cls().polish_search,
            layer1_search=SearchSettings(**d["layer1_search"])
            if "layer1_search" in d
            else cls().layer1_search,
            viapoints=ViaPointSettings(**d.get("viapoints", {})),
            polish=bool(d.get("polish", True)),
            layer1_from_eq8=bool(d.get("layer1_from_eq8", True)),
            max_restarts=int(d.get("max_restarts", 5)),
            single_t_lower=float(d.get("single_t_lower", 0.05)),
            seeded_swarm=float(d.get("seeded_swarm", 0.5)),
        )
