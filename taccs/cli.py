"""Command line: ``taccs plan``, ``taccs replay``, ``taccs show``.

Examples::

    taccs plan configs/case1.yaml --seed 0 --json plan.json --html replay.html
    taccs replay plan.json --html replay.html
    taccs show configs/case1.yaml --q 0 30 -40 0 60 0 0 0 0 0 0 0

Cases and campaign specs may be given by the name of a shipped example (``taccs plan case1``).

Exit codes: 0 success; 2 bad input (case file, plan file, arguments, an output file that cannot be written;
one line naming the file / field / value); 3 no plan (a pre-check or the planner refused: the reason and the
constraint); 4 viewer failure (no meshcat server); 130 interrupted (Ctrl-C: prints "interrupted", leaves no
partial file); 1 an internal error (one line; ``--debug`` prints the traceback).

Output files are written atomically (a temporary file in the same folder, then ``os.replace``): an existing
file is replaced only by a complete new one, and a failed write leaves it as it was.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import signal
import sys
import tempfile
import threading
import time
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from taccs.errors import PlanFileError, PlanningError, TaccsError, ViewerError
from taccs.settings import DEFAULT_METHOD, METHOD_NAMES

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "EXIT_PLANNING_FAILED",
    "EXIT_VIEWER",
    "OutputError",
    "atomic_output",
    "format_summary",
    "main",
]

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_BAD_INPUT = 2
EXIT_PLANNING_FAILED = 3
EXIT_VIEWER = 4
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as shells report it


class OutputError(TaccsError, OSError):
    """An output file that cannot be written (the message names the path and the reason)."""


@contextlib.contextmanager
def atomic_output(path: Path) -> Iterator[Path]:
    """A temporary path beside ``path`` to write to; on success it replaces ``path`` atomically.

    On any failure (a full disk, Ctrl-C) the temporary file is removed and ``path`` is left as it was.

    Raises:
        OutputError: the folder cannot be created or the file cannot be written, naming ``path``.
    """
    path = Path(path)
    tmp: Path | None = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        # Ctrl-C between creating the file and knowing its name would leave it behind: SIGINT waits.
        masked = hasattr(signal, "pthread_sigmask")
        old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT}) if masked else None
        try:
            fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
            os.close(fd)
            tmp = Path(tmp_name)
        finally:
            if masked:
                signal.pthread_sigmask(signal.SIG_SETMASK, old)  # a pending Ctrl-C is raised from here on
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
    except BaseException:
        if tmp is not None:
            tmp.unlink(missing_ok=True)
        raise
    try:
        yield tmp
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _write_text(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically, flushed to disk first (so a full disk fails here)."""
    with atomic_output(path) as tmp, open(tmp, "w", encoding="utf-8") as handle:
        handle.write(text)
        handle.flush()
        os.fsync(handle.fileno())
    return Path(path)


def _finite_float(text: str) -> float:
    """argparse type: a finite number (``nan`` and ``inf`` are refused with exit code 2)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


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
    if plan.timed_motion is not None:  # through via-points (method "viapoints")
        n1 = int(np.sum(np.cumsum(plan.timed_motion.durations)[:-1] < plan.T_A1 - 1e-9))
        n, hand = plan.via_points.shape[0], int(0.0 < plan.T_A1 < plan.T)
        line = f"  via-points {n} (arm 1 {n1}, hand-over {hand}, arm 2 {n - n1 - hand}), rest-to-rest timing"
        vp = plan.objectives.get("viapoints", {})
        straight = vp.get("straight_F")
        if straight is not None:
            line += f"; straight-only F {straight:.3f} (quintic"
            if "straight_timed_F" in vp:
                line += f"; {vp['straight_timed_F']:.3f} rest-to-rest"
            line += f"), gain {1 - plan.F / straight:.1%}"
        lines.insert(-1, line)
        if "searched" in vp:  # the straight-vs-via policy (ViaPointSettings.straight / via_above)
            lines.insert(-1, "  " + _policy_summary(vp, plan.settings))
    return "\n".join(lines)


def _policy_summary(vp: dict[str, float], settings: dict) -> str:
    """Why a via-point plan is straight or not: the clearance's cost, and the best via-point motion's F."""
    above = settings.get("planner", {}).get("viapoints", {}).get("via_above")
    above_txt = f" (via_above {above:.0%})" if isinstance(above, int | float) else ""
    cost = vp.get("clearance_cost")
    why = "no straight motion" if cost is None else f"clearance cost {cost:.1%}{above_txt}"
    if not vp["searched"]:
        return f"{why}: straight, via-points not searched"
    via = vp.get("via_F")
    found = f"best via F {via:.3f}" if via is not None else "none found below the straight F"
    return f"{why}: via-points searched, {found}"


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="taccs",
        description="TACCS motion planning (Xu et al. 2024).",
        epilog="Exit codes: 0 success, 2 bad input, 3 no plan, 4 viewer unreachable, 130 interrupted, "
        "1 internal error (rerun with --debug for the traceback).",
    )
    ap.add_argument("--debug", action="store_true", help="print the traceback of an unexpected error")
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("plan", help="plan the motion of a case")
    p.add_argument("case", help="case file, or a shipped example's name (case1, case2)")
    p.add_argument(
        "--method",
        choices=METHOD_NAMES,
        default=DEFAULT_METHOD,
        help="direct (default: the minimum of Eq. 8), bilayer (Algorithm A2) or single (Algorithm A1)",
    )
    p.add_argument("--seed", type=_seed, default=0, help="PSO seed, >= 0 (default 0)")
    p.add_argument(
        "--json",
        type=Path,
        help="write the plan here (format taccs.plan/1); an existing file is replaced atomically",
    )
    p.add_argument(
        "--html", type=Path, help="write a self-contained replay HTML here (an existing file is replaced)"
    )
    p.add_argument("--no-polish", action="store_true", help="report the PSO's result without local polish")
    p.add_argument("--quiet", action="store_true", help="no progress display")

    r = sub.add_parser("replay", help="replay a plan JSON in meshcat")
    r.add_argument("plan", type=Path, help="plan JSON written by `taccs plan --json`")
    r.add_argument("--html", type=Path, help="write a self-contained HTML file instead of serving")
    r.add_argument("--case", help="case file to show and verify it in (default: the plan's case)")

    s = sub.add_parser("show", help="show a configuration of the robot in a case's scene")
    s.add_argument("case", help="case file, or a shipped example's name (case1, case2)")
    s.add_argument(
        "--q", type=_finite_float, nargs=12, metavar="Q", help="12 joint angles (deg unless --rad)"
    )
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
    import json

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
        text = json.dumps(result.to_dict(), indent=2, allow_nan=False) + "\n"  # as Plan.to_json writes it
        print(f"plan written to {_write_text(args.json, text)}")
    if args.html:
        from taccs.viz import replay

        with atomic_output(args.html) as tmp:
            replay(result, html=tmp, case=case)
        print(f"replay written to {args.html}")
    return EXIT_OK


def _cmd_replay(args: argparse.Namespace) -> int:
    from taccs.planning.result import load_plan
    from taccs.viz import replay

    # Verified first: a malformed or tampered plan is refused naming the failed check (exit 2).
    plan = load_plan(args.plan, case=args.case)
    if not plan.verification.verified:
        print(
            f"taccs replay: note: {args.plan} only partly verified: {plan.verification.reason}",
            file=sys.stderr,
        )
    # The viewer reads the file itself so that a foreign plan gets its specific message.
    if args.html:
        with atomic_output(args.html) as tmp:
            replay(args.plan, html=tmp, case=args.case, zmq_url=args.zmq_url)
        print(f"replay written to {args.html}")
    else:
        _wait_for_viewer(replay(args.plan, html=None, case=args.case, zmq_url=args.zmq_url))
    return EXIT_OK


def _cmd_show(args: argparse.Namespace) -> int:
    from taccs.case import load_case
    from taccs.viz import show

    case = load_case(args.case)
    q = None
    if args.q is not None:
        q = np.asarray(args.q, dtype=float)
        q = q if args.rad else np.radians(q)
    if args.html:
        with atomic_output(args.html) as tmp:
            show(case, q, html=tmp, zmq_url=args.zmq_url)
        print(f"scene written to {args.html}")
    else:
        _wait_for_viewer(show(case, q, html=None, zmq_url=args.zmq_url))
    return EXIT_OK


def _one_line(text: str) -> str:
    """A message on one line (a YAML or library message may span several)."""
    return " ".join(part.strip() for part in str(text).splitlines() if part.strip())


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``taccs`` command; returns the exit code (see the module docstring)."""
    try:
        args = _parser().parse_args(argv)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    command = f"taccs {args.command}"
    try:
        from taccs.campaign import main_from_args

        commands = {"plan": _cmd_plan, "replay": _cmd_replay, "show": _cmd_show, "campaign": main_from_args}
        return commands[args.command](args)
    except KeyboardInterrupt:
        # Output files are written atomically, so nothing partial is left behind; a kernel compile still
        # running in the background is stopped rather than waited for.
        from taccs import _jit

        _jit.abandon()
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except PlanningError as exc:
        constraint = f" (constraint: {exc.constraint})" if exc.constraint else ""
        print(f"{command}: planning failed{constraint}: {_one_line(exc)}", file=sys.stderr)
        return EXIT_PLANNING_FAILED
    except PlanFileError as exc:
        check = f" (check: {exc.check})" if exc.check else ""
        print(f"{command}: plan refused{check}: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ViewerError as exc:
        # A missing / malformed plan file is bad input; a viewer that cannot start is not.
        code = EXIT_BAD_INPUT if _is_input_problem(exc) else EXIT_VIEWER
        print(f"{command}: {_one_line(exc)}", file=sys.stderr)
        return code
    except (TaccsError, ValueError, OSError) as exc:
        print(f"{command}: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as exc:  # noqa: BLE001 - the last resort: one line, never a traceback unless asked
        if args.debug:
            raise
        print(
            f"{command}: internal error: {type(exc).__name__}: {_one_line(exc)} "
            "(rerun with --debug for the traceback, and please report it)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


def _is_input_problem(exc: ViewerError) -> bool:
    text = str(exc).lower()
    return any(w in text for w in ("not found", "does not exist", "malformed", "not a", "missing", "json"))


if __name__ == "__main__":
    sys.exit(main())
