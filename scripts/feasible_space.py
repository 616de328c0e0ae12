"""Reproduce the feasible-space analysis of Section 5 (Fig. 7) and its point clouds (Figs. 9, 10).

Monte Carlo samples of frame 2's six variables (dx, dy, dz, alpha, beta, gamma) of Eq. 2, kept where both arms
have an IK solution within the joint limits (arm 1 to frame 2, arm 2 from frame 2 to the case's target),
then the box holding a proportion p of the valid (dx, dy, dz) points (the rule is in
``taccs.planning.feasible_space``), the angles keeping their full ranges. Writes, into ``--out``:

- ``<case>_position_cloud.png``, ``<case>_angle_cloud.png``: the two 3-D scatters with the box (red) and the
  paper's Table 4 box (dashed green), like Figs. 9/10;
- ``<case>_bounds.json`` and ``<case>_bounds.csv``: the bounds for every requested proportion (mm / deg)
  beside the paper's Table 4 constraints;
- ``<case>_points.npz``: the valid samples (SI) for reuse.

Example::

    python scripts/feasible_space.py --case configs/case1.yaml --samples 200000 --seed 0 --proportion 0.9 \
        --out out/feasible
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from taccs.case import load_case
from taccs.planning.feasible_space import (
    BOX_RULES,
    box_fraction,
    default_sample_bounds,
    feasible_bounds,
    sample_feasible_space,
)
from taccs.results.figures import plot_point_clouds
from taccs.results.tables import PAPER_BOUNDS, write_csv

_NAMES = ("dx", "dy", "dz", "alpha", "beta", "gamma")
_UNITS = ("mm", "mm", "mm", "deg", "deg", "deg")
_TO_PAPER = np.array([1e3, 1e3, 1e3, 180.0 / math.pi, 180.0 / math.pi, 180.0 / math.pi])


def _parse_sample_bounds(text: str | None, robot: object) -> np.ndarray:
    """``dx_lo,dx_hi,...,gamma_hi`` in mm / deg -> (6, 2) SI; default: arm 1's reach box, full angles."""
    if text is None:
        return default_sample_bounds(robot)
    values = [float(v) for v in text.split(",")]
    if len(values) != 12:
        raise SystemExit(f"--sample-bounds needs 12 numbers (min, max of 6 variables), got {len(values)}")
    return np.asarray(values).reshape(6, 2) / _TO_PAPER[:, None]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--case", required=True, help="case file, e.g. configs/case1.yaml")
    parser.add_argument("--samples", type=int, default=200_000, help="Monte Carlo samples N (default 200000)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--proportion",
        type=float,
        nargs="+",
        default=[0.9],
        help="proportion(s) p of the valid points inside the box; the first is plotted (default 0.9)",
    )
    parser.add_argument("--rule", choices=BOX_RULES, default="shortest", help="box selection rule")
    parser.add_argument(
        "--sample-bounds",
        default=None,
        help="12 comma-separated numbers: min,max of dx,dy,dz [mm], alpha,beta,gamma [deg]; "
        "default arm 1's reach box about its shoulder and the full angle ranges",
    )
    parser.add_argument("--out", type=Path, default=Path("out/feasible_space"))
    args = parser.parse_args(argv)

    case = load_case(args.case)
    bounds = _parse_sample_bounds(args.sample_bounds, case.robot)
    t0 = time.perf_counter()
    space = sample_feasible_space(
        case.robot,
        case.target,
        args.samples,
        seed=args.seed,
        sample_bounds=bounds,
        joint_lower=case.joint_lower,
        joint_upper=case.joint_upper,
    )
    elapsed = time.perf_counter() - t0
    n_valid = int(space.valid.sum())
    print(
        f"{case.name}: {n_valid} of {args.samples} samples valid ({100 * space.valid_fraction:.2f} %) "
        f"in {elapsed:.2f} s"
    )
    if n_valid == 0:
        print("no valid sample; widen --sample-bounds or raise --samples", file=sys.stderr)
        return 1

    paper = PAPER_BOUNDS.get(case.name)
    results = []
    rows = []
    for p in args.proportion:
        b = feasible_bounds(space, p, args.rule) * _TO_PAPER[:, None]
        frac = box_fraction(space.points[:, :3], b[:3] / _TO_PAPER[:3, None])
        entry = {
            "proportion": p,
            "contained": frac,
            "bounds": {n: [float(b[i, 0]), float(b[i, 1])] for i, n in enumerate(_NAMES)},
        }
        results.append(entry)
        print(f"p = {100 * p:.0f} % (box holds {100 * frac:.2f} % of the valid points):")
        for i, (name, unit) in enumerate(zip(_NAMES, _UNITS, strict=True)):
            ref = f"   paper [{paper[name][0]:g}, {paper[name][1]:g}]" if paper else ""
            print(f"  {name:>5} [{b[i, 0]:9.1f}, {b[i, 1]:9.1f}] {unit}{ref}")
            rows.append(
                {
                    "case": case.name,
                    "proportion": p,
                    "variable": name,
                    "unit": unit,
                    "min": b[i, 0],
                    "max": b[i, 1],
                    "paper_min": paper[name][0] if paper else math.nan,
                    "paper_max": paper[name][1] if paper else math.nan,
                    "contained": frac,
                }
            )

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    summary = {
        "case": case.name,
        "case_file": str(args.case),
        "samples": args.samples,
        "seed": args.seed,
        "valid": n_valid,
        "rule": args.rule,
        "units": {"length": "mm", "angle": "deg"},
        "sample_bounds": {n: (bounds[i] * _TO_PAPER[i]).tolist() for i, n in enumerate(_NAMES)},
        "results": results,
        "paper_bounds": {k: list(v) for k, v in paper.items()} if paper else None,
    }
    (out / f"{case.name}_bounds.json").write_text(json.dumps(summary, indent=2) + "\n")
    write_csv(rows, out / f"{case.name}_bounds.csv")
    np.savez_compressed(
        out / f"{case.name}_points.npz", points=space.points, sample_bounds=space.sample_bounds
    )

    pts = space.points * _TO_PAPER
    b0 = feasible_bounds(space, args.proportion[0], args.rule) * _TO_PAPER[:, None]
    paper_box = np.array([paper[n] for n in _NAMES]) if paper else None
    title = f"{case.name}: {n_valid} valid of {args.samples}, box p = {100 * args.proportion[0]:.0f} %"
    plot_point_clouds(
        pts[:, :3],
        b0[:3],
        out / f"{case.name}_position_cloud.png",
        ("dx (mm)", "dy (mm)", "dz (mm)"),
        title=title,
        paper_box=None if paper_box is None else paper_box[:3],
    )
    plot_point_clouds(
        pts[:, 3:],
        b0[3:],
        out / f"{case.name}_angle_cloud.png",
        ("alpha (deg)", "beta (deg)", "gamma (deg)"),
        title=title,
    )
    print(f"wrote {out}/{case.name}_{{position,angle}}_cloud.png, _bounds.json, _bounds.csv, _points.npz")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
