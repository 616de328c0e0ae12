"""How hard a case is for a planner: the fraction of random targets with free straight motions, and whether
given target configurations (for example another case's optimum) are feasible in it.

Random targets are drawn as the planners' layer 1 sees them: frame-2 poses uniform in the case's box (uniform
rotations within its angle rows) and every IK branch pair within the joint limits. A candidate is free when
both straight joint-space motions (arm 1, then arm 2) keep the exact Coal clearance >= the threshold and no
self-contact at samples at most ``--step`` of the largest joint stroke apart (the check of
``scripts/best_known.py``: a coarse screen, then the full check of the survivors). Prints and writes
(``--out``) the fractions of poses with IK, of candidates (pose x branch pair) clear at the target (Coal, the
target configuration only) and free, and of poses with at least one free branch pair.

Example::

    python scripts/scene_difficulty.py sceneB_narrow_windows --poses 2000
    python scripts/scene_difficulty.py sceneA_blocked_sweep \\
        --check-q docs/results/best_known.json:case1
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import best_known as bk  # noqa: E402  (the sibling script: one exact model and one check)

from taccs.case import load_case  # noqa: E402


def free_fraction(search: bk.Search, n_poses: int, step: float, max_candidates: int) -> dict:
    """Fractions of random poses / candidates whose straight motions are free (see the module doc)."""
    poses = search.random_poses(n_poses)
    q, valid = search.robot.ik_batch(poses, search.lim.target)
    lim = search.lim
    within = valid & ((q >= lim.lower) & (q <= lim.upper)).all(axis=2)
    pose_idx, branch = np.nonzero(within)
    n_cand = len(pose_idx)
    pick = np.arange(n_cand)
    if n_cand > max_candidates:
        pick = np.sort(search.rng.choice(n_cand, max_candidates, replace=False))
    free = np.zeros(len(pick), dtype=bool)
    clear = np.zeros(len(pick), dtype=bool)
    t = time.perf_counter()
    for k, i in enumerate(pick):
        qc = q[pose_idx[i], branch[i]]
        clear[k] = search.screen(qc, False)
        if clear[k] and search.screen(qc, True):
            free[k] = bk.verify(search.em, lim, qc, step, True).ok
        if k and k % 2000 == 0:
            bk.log(
                f"  {k}/{len(pick)} candidates, {free[:k].mean():.2%} free ({time.perf_counter() - t:.0f} s)"
            )
    checked_poses = np.unique(pose_idx[pick])
    free_poses = np.unique(pose_idx[pick][free])
    return {
        "poses": n_poses,
        "poses_with_ik": int(within.any(axis=1).sum()),
        "candidates": int(n_cand),
        "candidates_checked": int(len(pick)),
        "candidates_clear_at_target": int(clear.sum()),
        "candidates_free": int(free.sum()),
        "fraction_candidates_free": float(free.mean()) if len(pick) else 0.0,
        "fraction_poses_with_a_free_candidate": float(len(free_poses) / max(len(checked_poses), 1)),
        "step_deg": step / bk.DEG,
        "seed": search.settings.seed,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("case")
    parser.add_argument("--poses", type=int, default=2000, help="random frame-2 poses")
    parser.add_argument("--max-candidates", type=int, default=20000, help="pose x branch pairs checked")
    parser.add_argument("--step", type=float, default=0.5, help="largest joint step between samples [deg]")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--check-q",
        nargs="*",
        default=[],
        help="JSON:case[:objective] entries of a best_known.json whose q_T to check in this case",
    )
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    case = load_case(args.case)
    search = bk.Search(case, bk.Settings(seed=args.seed))
    out: dict = {"case": case.name, "checks": {}}
    for spec in args.check_q:
        path, name, *obj = spec.split(":")
        entry = json.loads(Path(path).read_text())["cases"][name]["objectives"][obj[0] if obj else "F"]
        q = np.array(entry["q_T"])
        c = bk.verify(search.em, search.lim, q, args.step * bk.DEG, True)
        out["checks"][spec] = {
            "feasible": c.ok,
            "reasons": c.reasons,
            "min_clearance_mm": c.min_clear * 1e3,
            "pair": list(c.min_clear_pair),
            "where": c.min_clear_where,
        }
        print(f"{spec}: feasible {c.ok}, clearance {c.min_clear * 1e3:.2f} mm {c.min_clear_pair} {c.reasons}")
    if args.poses > 0:
        t = time.perf_counter()
        frac = free_fraction(search, args.poses, args.step * bk.DEG, args.max_candidates)
        frac["wall_time_s"] = time.perf_counter() - t
        out["free"] = frac
        print(
            f"{case.name}: {frac['poses_with_ik']}/{frac['poses']} poses with IK, "
            f"{frac['candidates_free']}/{frac['candidates_checked']} candidates free "
            f"({frac['candidates_clear_at_target']} clear at the target) "
            f"({frac['fraction_candidates_free']:.3%}), poses with a free candidate "
            f"{frac['fraction_poses_with_a_free_candidate']:.3%} ({frac['wall_time_s']:.0f} s)"
        )
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
