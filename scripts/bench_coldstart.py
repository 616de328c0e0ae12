"""Measure the cold start: the README's main command in a fresh venv, first run (numba's cache empty, so the
compiled kernels compile in the background while the references serve) and second run (cache warm).

It builds the wheel of this checkout, makes a fresh venv, installs the wheel (not editable), and runs the
main command (``taccs plan case1 --seed 0 --json out/plan.json --html out/replay.html``) twice from an empty
folder, with ``NUMBA_CACHE_DIR`` and ``PYTHONPATH`` unset, so that numba caches where it would for a user
(``__pycache__`` of the installed package). For each run it prints the planning time the command reports
(``wall time``), the process's total wall time (the first run waits at exit for the background compiles, so
that the cache is left warm), and the load average of the machine before it.

By default the venv gets its dependencies from an existing environment (``--deps-from``, the interpreter
running this script) through a ``.pth`` file, as ``.ci/wheel_check`` does; ``--full-install`` installs them
from the package index instead (minutes). Either way taccs itself is only the fresh wheel.

    python scripts/bench_coldstart.py [--deps-from PYTHON | --full-install] [--runs 2] [--numpy-run]

``--numpy-run`` adds a run with ``TACCS_KERNELS=numpy`` (the numpy / scalar references alone, what serves
a cold first run until the compiled kernels arrive).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WALL = re.compile(r"wall time ([0-9.]+) s")


def main_command() -> list[str]:
    """The README's main command, without the clone's install steps: ``taccs plan ...``."""
    text = (ROOT / "README.md").read_text()
    block = text.split("<!-- main-command -->", 1)[1].split("```", 2)[1]
    line = block.strip().splitlines()[-1]
    return ("taccs " + line.split("taccs ", 1)[1]).split()


def run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, check=True, text=True, capture_output=True, **kw)


def make_venv(tmp: Path, deps_from: str | None) -> Path:
    """A fresh venv with the wheel of this checkout installed; returns its bin folder."""
    dist = tmp / "dist"
    run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--wheel-dir", str(dist), str(ROOT)])
    wheel = next(dist.glob("taccs-*.whl"))
    venv = tmp / "venv"
    run([getattr(sys, "_base_executable", sys.executable), "-m", "venv", str(venv)])
    py = venv / "bin" / "python"
    if deps_from is not None:
        # the dependencies of an existing environment, not its taccs (as .ci/wheel_check)
        code = "import sysconfig; print(sysconfig.get_paths()['purelib'])"
        deps_site = Path(run([deps_from, "-c", code]).stdout.strip())
        new_site = Path(run([str(py), "-c", code]).stdout.strip())
        lines = [str(deps_site)]
        for pth in sorted(deps_site.glob("*.pth")):
            if "editable" in pth.name or "taccs" in pth.name:
                continue
            lines += [ln for ln in pth.read_text().splitlines() if ln.startswith("import")]
        (new_site / "taccs_bench_dependencies.pth").write_text("\n".join(lines) + "\n")
        run([str(py), "-m", "pip", "install", "--quiet", "--no-deps", str(wheel)])
    else:
        run([str(py), "-m", "pip", "install", "--quiet", str(wheel)])
    return venv / "bin"


def numba_cache_files(bin_dir: Path) -> list[Path]:
    """numba's cache files of the installed taccs (none in a fresh venv)."""
    code = "import taccs, os; print(os.path.dirname(taccs.__file__))"
    # from the venv's folder: `python -c` puts the working folder first on sys.path, and a checkout there
    # would be imported instead of the installed wheel
    out = run([str(bin_dir / "python"), "-c", code], env=clean_env(bin_dir), cwd=bin_dir.parent)
    pkg = Path(out.stdout.strip())
    return [p for p in pkg.rglob("__pycache__/*") if p.suffix in (".nbi", ".nbc")]


def clean_env(bin_dir: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "PYTHONPATH", "TACCS_KERNELS")}
    env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    env.pop("VIRTUAL_ENV", None)
    return env


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--deps-from", default=sys.executable, help="python whose dependencies the venv uses")
    group.add_argument("--full-install", action="store_true", help="install the dependencies from the index")
    parser.add_argument("--runs", type=int, default=2, help="runs of the main command (the first is cold)")
    parser.add_argument("--keep", type=Path, default=None, help="build the venv here and keep it")
    parser.add_argument("--json", type=Path, default=None, help="write the results here")
    parser.add_argument(
        "--numpy-run", action="store_true", help="also a run with TACCS_KERNELS=numpy (the references alone)"
    )
    args = parser.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="taccs-cold-")) if args.keep is None else args.keep
    tmp.mkdir(parents=True, exist_ok=True)
    try:
        t0 = time.perf_counter()
        bin_dir = make_venv(tmp, None if args.full_install else args.deps_from)
        print(
            f"fresh venv with the wheel of {ROOT.name} in {time.perf_counter() - t0:.0f} s ({tmp / 'venv'})"
        )
        stale = numba_cache_files(bin_dir)
        for p in stale:
            p.unlink()
        print(f"numba cache files of the installed taccs before the first run: {len(stale)} (removed)")
        cmd = main_command()
        print("+ " + " ".join(cmd))
        rows = []
        labels = ["cold" if i == 0 else "warm" for i in range(args.runs)] + (
            ["numpy"] if args.numpy_run else []
        )
        for i, label in enumerate(labels):
            work = tmp / f"run{i + 1}"
            shutil.rmtree(work, ignore_errors=True)
            work.mkdir()
            load = os.getloadavg()[0]
            start = time.perf_counter()
            env = clean_env(bin_dir)
            if label == "numpy":
                env["TACCS_KERNELS"] = "numpy"
            out = run(cmd, cwd=work, env=env)
            total = time.perf_counter() - start
            match = WALL.search(out.stdout)
            rows.append(
                {
                    "run": i + 1,
                    "cache": label,
                    "planning_s": float(match.group(1)) if match else None,
                    "total_wall_s": total,
                    "load_1min": load,
                    "cache_files_after": len(numba_cache_files(bin_dir)),
                }
            )
        print(f"{'run':>4} {'kernels':>12} {'planning [s]':>13} {'total wall [s]':>15} {'load (1 min)':>13}")
        for r in rows:
            print(
                f"{r['run']:>4} {r['cache']:>12} {r['planning_s']:>13.2f} {r['total_wall_s']:>15.2f} "
                f"{r['load_1min']:>13.2f}"
            )
        after = rows[0]["cache_files_after"]
        print(f"numba cache files after the first run: {after} (this machine: {os.cpu_count()} cores)")
        if args.json is not None:
            args.json.write_text(json.dumps(rows, indent=2))
    finally:
        if args.keep is None:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
