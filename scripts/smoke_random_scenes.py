"""Smoke runs on scenes nobody tuned for: case 1 with random extra box obstacles, every method, one seed.

Each scene adds 1-3 axis-aligned boxes (centres uniform in ``--region``, half sizes 80-400 mm) to a base case
and plans it with each of ``--methods``. A line per (scene, method): F, the exact clearance (Coal, as
finalize re-checks it) and the wall time, or the PlanningError's constraint and message, or a crash with its
traceback. The last lines count plans, refusals and crashes, and the slowest run. The scenes are
reproducible from ``--seed``; ``--keep DIR`` writes their case files there.

It asserts nothing: a reader looks for crashes, refusals of tasks that look feasible, and slow runs (the
hop rule of ``taccs.planning.basins`` and the enclosed-target refusal of ``taccs.planning.screening`` came
from such runs).

Example::

    OPENBLAS_NUM_THREADS=1 python scripts/smoke_random_scenes.py --scenes 6 --seed 4
    python scripts/smoke_random_scenes.py --scenes 12 --methods direct --keep out/random_scenes
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
import traceback
from pathlib import Path

import numpy as np
import yaml

_REPO = Path(__file__).resolve().parents[1]


def _box(name: str, lo: np.ndarray, hi: np.ndarray) -> dict:
    corners = [(lo[0], lo[1]), (hi[0], lo[1]), (hi[0], hi[1]), (lo[0], hi[1])]
    vertices = [
        [round(float(x), 1), round(float(y), 1), round(float(z), 1)]
        for z in (lo[2], hi[2])
        for x, y in corners
    ]
    return {"name": name, "kind": "box", "vertices": vertices}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--base", type=Path, default=_REPO / "configs" / "case1.yaml", help="case file (mm)")
    parser.add_argument("--scenes", type=int, default=6)
    parser.add_argument("--seed", type=int, default=0, help="seed of the obstacles")
    parser.add_argument("--plan-seed", type=int, default=0, help="seed of every plan")
    parser.add_argument("--methods", nargs="+", default=["direct", "single", "bilayer"])
    parser.add_argument(
        "--region",
        type=float,
        nargs=6,
        default=[800, -1500, 700, 3500, 1500, 2600],
        metavar=("XLO", "YLO", "ZLO", "XHI", "YHI", "ZHI"),
        help="box of the obstacle centres [mm] (frame 1)",
    )
    parser.add_argument("--keep", type=Path, help="write the scenes' case files here")
    args = parser.parse_args(argv)
    if args.base.suffix not in (".yaml", ".yml") or not args.base.is_file():
        parser.error(f"--base {args.base}: not a YAML case file")

    import taccs
    from taccs.errors import PlanningError

    base = yaml.safe_load(args.base.read_text())
    if base.get("units", {}).get("length") != "mm":
        parser.error(f"--base {args.base}: field units.length must be mm (the boxes are drawn in mm)")
    rng = np.random.default_rng(args.seed)
    region = np.array(args.region, dtype=float).reshape(2, 3)
    folder = args.keep or Path(tempfile.mkdtemp(prefix="taccs_random_scenes_"))
    folder.mkdir(parents=True, exist_ok=True)
    counts = {"plans": 0, "refusals": 0, "crashes": 0}
    slowest = (0.0, "")
    for k in range(args.scenes):
        doc = dict(base)
        extra = []
        for j in range(int(rng.integers(1, 4))):
            centre = rng.uniform(region[0], region[1])
            half = rng.uniform(80.0, 400.0, 3)
            extra.append(_box(f"X{j}", centre - half, centre + half))
        doc["obstacles"] = list(base["obstacles"]) + extra
        doc["name"] = f"random{args.seed}_{k}"
        path = folder / f"{doc['name']}.yaml"
        path.write_text(yaml.safe_dump(doc, sort_keys=False))
        case = taccs.load_case(path)
        for method in args.methods:
            t0 = time.perf_counter()
            try:
                p = taccs.plan(case, method=method, seed=args.plan_seed)
                wall = time.perf_counter() - t0
                counts["plans"] += 1
                line = f"F {p.F:.4f}  clearance {1e3 * p.min_clearance_exact:.1f} mm (exact)"
            except PlanningError as exc:
                wall = time.perf_counter() - t0
                counts["refusals"] += 1
                line = f"PlanningError [{exc.constraint}] {exc}"
            except Exception:  # noqa: BLE001 - a smoke run reports every crash and goes on
                wall = time.perf_counter() - t0
                counts["crashes"] += 1
                line = "CRASH\n" + traceback.format_exc()
            slowest = max(slowest, (wall, f"{doc['name']} {method}"))
            print(f"{doc['name']} {method:8s} {wall:6.1f} s  {line}", flush=True)
    print(
        f"\n{counts['plans']} plans, {counts['refusals']} refusals, {counts['crashes']} crashes; slowest "
        f"{slowest[1]} ({slowest[0]:.1f} s); scenes in {folder}"
    )
    return 1 if counts["crashes"] else 0


if __name__ == "__main__":
    sys.exit(main())
