"""Command line: ``taccs plan``, ``taccs replay``, ``taccs show``.

Examples::

    taccs plan configs/case1.yaml --seed 0 --json plan.json --html replay.html
    taccs replay plan.json --html replay.html
    taccs show configs/case1.yaml --q 0 30 -40 0 60 0 0 0 0 0 0 0

Exit codes: 0 success, 2 bad input (case file, plan file, arguments; the message says what is wrong),
3 planning failed (the PlanningError's reason and constraint), 4 viewer failure (no meshcat server).
"""

from __future__ import annotations

import argparse
import math
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from taccs.errors import PlanningError, TaccsError, ViewerError

__all__ = ["EXIT_BAD_INPUT", "EXIT_OK", "EXIT_PLANNING_FAILED", "EXIT_VIEWER", "format_summary", "main"]

EXIT_OK = 0
EXIT_BAD_INPUT = 2
EXIT_PLANNING_FAILED = 3
EXIT_VIEWER = 4


class _Progress:
    """Progress of the PSO layers on stderr: layer, iteration, best value.

    On a terminal the current layer's line is rewritten in place; otherwise (a log file) each layer's last
    line is written once at the end. Thread-safe (the two layer-2 optimisations report concurrently).
    """

    def __init__(self, stream=None, min_interval: float = 0.05) -> None:  # noqa: ANN001
        self.stream = stream or sys.stderr
        self.tty = _isatty(self.stream)
        self.min_interval = min_interval
        self.layer: str | None = None
        self.lines: dict[str, str] = {}
        self._last = 0.0
        self._lock = threading.Lock()

    def __call__(self, layer: str, iteration: int, best: float) -> None:
        best_txt = f"{best:.6f}" if math.isfinite(best) else "no feasible point yet"
        line = f"  {layer:<12s} iteration {iteration:4d}  best {best_txt}"
        with self._lock:
            self.lines[layer] = line
            if not self.tty:
                return
            if layer != self.layer:
                if self.layer is not None:
                    self.stream.write(f"\r{self.lines[self.layer]}\n")
                self.layer = layer
                self._last = 0.0
            now = time.monotonic()
            if now - self._last >= self.min_interval:
                self.stream.write(f"\r{line}")
                self.stream.flush()
                self._last = now

    def close(self) -> None:
        with self._lock:
            if self.tty:
                if self.layer is not None:
                    self.stream.write(f"\r{self.lines[self.layer]}\n")
            else:
                for line in self.lines.values():
                    self.stream.write(f"{line}\n")
            self.stream.flush()


def _isatty(stream) -> bool:  # noqa: ANN001
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def format_summary(plan) -> str:  # noqa: ANN001 - Plan
    """The plan in the units of Table 4 (mm, deg, deg/s, deg/s^2, s), plus clearance and timing."""
    p = np.asarray(plan.frame2_pose, dtype=float)
    pair = plan.min_clearance_pair
    pair_txt = f" ({pair[0]}-{pair[1]})" if pair else ""
    ex_pair = plan.min_clearance_exact_pair
    ex_txt = f" ({ex_pair[0]}-{ex_pair[1]})" if ex_pair else ""
    iters = ", ".join(f"{k} {v}" for k, v in plan.iterations.items())
    lines = [
        f"{plan.case_name}, {plan.method} optimisation, seed {plan.seed}",
        f"  dx {1e3 * p[0]:9.2f} mm   dy {1e3 * p[1]:9.2f} mm   dz {1e3 * p[2]:9.2f} mm",
        f"  alpha {math.degrees(p[3]):7.2f} deg  beta {math.degrees(p[4]):7.2f} deg  "
        f"gamma {math.degrees(p[5]):7.2f} deg",
        f"  V_max {math.degrees(plan.v_max):7.2f} deg/s   A_max {math.degrees(plan.a_max):7.2f} deg/s^2",
        f"  T {plan.T:.3f} s (T_A1 {plan.T_A1:.3f} s, T_A2 {plan.T_A2:.3f} s)   "
        f"Path {plan.path_length:.3f} (rad)"
        f"   F {plan.F:.3f}",
        f"  objective {plan.objective:.6f}",
        f"  min clearance {1e3 * plan.min_clearance:.1f} mm certified{pair_txt}, "
        f"{1e3 * plan.min_clearance_exact:.1f} mm exact (Coal){ex_txt}",
        f"  wall time {plan.wall_time:.2f} s, iterations: {iters}",
    ]
    return "\n".join(lines)


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="taccs", description="TACCS motion planning (Xu et al. 2024).")
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("plan", help="plan the motion of a case")
    p.add_argument("case", help="case file, e.g. configs/case1.yaml")
    p.add_argument(
        "--method",
        choices=("direct", "bilayer", "single"),
        default="direct",
        help="direct (default: the minimum of Eq. 8), bilayer (Algorithm A2) or single (Algorithm A1)",
    )
    p.add_argument("--seed", type=int, default=0, help="PSO seed (default 0)")
    p.add_argument("--json", type=Path, help="write the plan here (format taccs.plan/1)")
    p.add_argument("--html", type=Path, help="write a self-contained replay HTML here")
    p.add_argument("--no-polish", action="store_true", help="report the PSO's result without local polish")
    p.add_argument("--quiet", action="store_true", help="no progress display")

    r = sub.add_parser("replay", help="replay a plan JSON in meshcat")
    r.add_argument("plan", type=Path, help="plan JSON written by `taccs plan --json`")
    r.add_argument("--html", type=Path, help="write a self-contained HTML file instead of serving")
    r.add_argument("--case", help="case file to show it in (default: the plan's case)")

    s = sub.add_parser("show", help="show a configuration of the robot in a case's scene")
    s.add_argument("case", help="case file")
    s.add_argument("--q", type=float, nargs=12, metavar="Q", help="12 joint angles (deg unless --rad)")
    s.add_argument("--rad", action="store_true", help="--q is in rad")
    s.add_argument("--html", type=Path, help="write a self-contained HTML file instead of serving")
    for viewer_parser in (r, s):
        viewer_parser.add_argument("--zmq-url", help="an existing meshcat server, e.g. tcp://127.0.0.1:6000")

    from taccs.campaign import add_subparser

    add_subparser(sub)
    return ap


def _wait_for_viewer(url: str) -> None:
    print(f"meshcat viewer at {url} (Ctrl-C to quit)")
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        pass


def _cmd_plan(args: argparse.Namespace) -> int:
    from taccs.case import load_case
    from taccs.planning.api import plan as run_plan

    case = load_case(args.case)
    progress = None if args.quiet else _Progress()
    config = case.planner_config.replace(polish=not args.no_polish)
    try:
        result = run_plan(case, method=args.method, seed=args.seed, progress=progress, config=config)
    finally:
        if progress is not None:
            progress.close()
    print(format_summary(result))
    if args.json:
        print(f"plan written to {result.to_json(args.json)}")
    if args.html:
        from taccs.viz import replay

        out = replay(result, html=args.html, case=case)
        print(f"replay written to {out}")
    return EXIT_OK


def _cmd_replay(args: argparse.Namespace) -> int:
    from taccs.viz import replay

    # The viewer reads the file itself so that a missing or foreign plan gets its specific message.
    out = replay(args.plan, html=args.html, case=args.case, zmq_url=args.zmq_url)
    if args.html:
        print(f"replay written to {out}")
    else:
        _wait_for_viewer(out)
    return EXIT_OK


def _cmd_show(args: argparse.Namespace) -> int:
    from taccs.case import load_case
    from taccs.viz import show

    case = load_case(args.case)
    q = None
    if args.q is not None:
        q = np.asarray(args.q, dtype=float)
        q = q if args.rad else np.radians(q)
    out = show(case, q, html=args.html, zmq_url=args.zmq_url)
    if args.html:
        print(f"scene written to {out}")
    else:
        _wait_for_viewer(out)
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``taccs`` command; returns the exit code."""
    args = _parser().parse_args(argv)
    from taccs.campaign import main_from_args

    commands = {"plan": _cmd_plan, "replay": _cmd_replay, "show": _cmd_show, "campaign": main_from_args}
    try:
        return commands[args.command](args)
    except PlanningError as exc:
        constraint = f" (constraint: {exc.constraint})" if exc.constraint else ""
        print(f"taccs {args.command}: planning failed{constraint}: {exc}", file=sys.stderr)
        return EXIT_PLANNING_FAILED
    except ViewerError as exc:
        # A missing / malformed plan file is bad input; a viewer that cannot start is not.
        code = EXIT_BAD_INPUT if _is_input_problem(exc) else EXIT_VIEWER
        print(f"taccs {args.command}: {exc}", file=sys.stderr)
        return code
    except (TaccsError, ValueError, OSError) as exc:
        print(f"taccs {args.command}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


def _is_input_problem(exc: ViewerError) -> bool:
    text = str(exc).lower()
    return any(w in text for w in ("not found", "does not exist", "malformed", "not a", "missing", "json"))


if __name__ == "__main__":
    sys.exit(main())
