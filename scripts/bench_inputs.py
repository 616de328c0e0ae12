"""Time the strict loaders and the pre-checks (issue 10): a case of many small obstacles, each pre-check.

Prints wall times; no assertion (speed is measured here, not in the tests)::

    python scripts/bench_inputs.py --obstacles 10000
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import yaml

import taccs
from taccs.data import example_case
from taccs.planning import prechecks


def many_obstacles_case(n: int, folder: Path) -> Path:
    """Case 1 plus ``n`` 20 mm boxes in a grid 60 mm apart, far from the robot's path."""
    raw = yaml.safe_load(example_case("case1").read_text())
    for i in range(n):
        x, y = 5000 + (i % 100) * 60, -3000 + (i // 100) * 60
        loop = [(x, y), (x + 20, y), (x + 20, y + 20), (x, y + 20)]
        verts = [[a, b, 2000] for a, b in loop] + [[a, b, 2020] for a, b in loop]
        raw["obstacles"].append({"name": f"B{i}", "kind": "box", "vertices": verts})
    path = folder / f"case1_plus_{n}_boxes.yaml"
    path.write_text(yaml.safe_dump(raw, default_flow_style=None))
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--obstacles", type=int, default=10_000)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = many_obstacles_case(args.obstacles, Path(tmp))
        t0 = time.perf_counter()
        case = taccs.load_case(path)
        print(
            f"load_case, {len(case.obstacles)} obstacles ({path.stat().st_size / 1e6:.1f} MB): "
            f"{time.perf_counter() - t0:.2f} s"
        )
        for name in ("case1", "case2"):
            c = case if name == "case1" else taccs.load_case(name)
            for label, check in (
                ("reach", prechecks.check_reach),
                ("T_max", prechecks.check_t_max),
                ("frame2_ik", prechecks.check_frame2_ik),
                ("target_clearance", prechecks.check_target_clearance),
                ("wrist_clearance", prechecks.check_wrist_clearance),
                ("start", prechecks.check_start),
            ):
                t0 = time.perf_counter()
                check(c, c.robot)
                print(
                    f"  {name if c is not case else f'case1 + {args.obstacles} boxes'}: pre-check {label}: "
                    f"{1e3 * (time.perf_counter() - t0):.1f} ms"
                )


if __name__ == "__main__":
    main()
