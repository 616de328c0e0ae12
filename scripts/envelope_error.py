"""Reproduce Fig. 6 of Section 3: the distance error E = d_r - d_p caused by enveloping a disc with its
circumscribed regular N_e-gon, for R = 50, 100, 150, 200 mm and epsilon from 1 to 20 mm.

Writes ``envelope_error.csv`` (columns R_mm, epsilon_mm, N_e, d_r_mm, d_p_mm, E_mm) and ``envelope_error.png``
into ``--out``, prints the paper's two checks (R = 150 mm, epsilon = 17 mm gives E = 11.51 mm; E < 5 mm for
every radius when epsilon <= 5 mm) and exits with status 1 if either fails.

    python scripts/envelope_error.py --out results/ --step 0.25
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

from taccs.geometry.envelope_error import (
    CLAIM_BOUND_MM,
    CLAIM_EPSILON_MM,
    WORKED_POINT,
    WORKED_POINT_TOL_MM,
    EnvelopeErrorTable,
    envelope_error_table,
)


def _plot(table: EnvelopeErrorTable, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for R in np.unique(table.R_mm):
        sel = table.R_mm == R
        ax.plot(table.epsilon_mm[sel], table.E_mm[sel], marker=".", label=f"R = {R:g} mm")
    ax.plot(np.unique(table.epsilon_mm), np.unique(table.epsilon_mm), "k:", lw=0.8, label="E = epsilon")
    ax.set_xlabel("epsilon [mm]")
    ax.set_ylabel("E = d_r - d_p [mm]")
    ax.set_title("Envelope error of the shortest distance (Fig. 6)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--out", type=Path, default=Path.cwd(), help="output folder (default: current directory)"
    )
    parser.add_argument("--step", type=float, default=1.0, help="epsilon step [mm] (default 1)")
    parser.add_argument("--eps-max", type=float, default=20.0, help="largest epsilon [mm] (default 20)")
    parser.add_argument(
        "--seed", type=int, default=0, help="unused (the study is deterministic); kept for uniformity"
    )
    args = parser.parse_args(argv)

    n = int(round((args.eps_max - 1.0) / args.step)) + 1
    eps = np.linspace(1.0, 1.0 + (n - 1) * args.step, n)
    # The checked epsilons must be rows of the table whatever the step.
    eps = np.unique(np.concatenate([eps, [WORKED_POINT[1]], np.arange(1.0, CLAIM_EPSILON_MM + 1.0)]))
    table = envelope_error_table(eps)

    args.out.mkdir(parents=True, exist_ok=True)
    csv_path = args.out / "envelope_error.csv"
    with csv_path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(EnvelopeErrorTable.COLUMNS)
        for R, e, ne, dr, dp, E in table.rows():
            writer.writerow([f"{R:g}", f"{e:g}", ne, f"{dr:.6f}", f"{dp:.6f}", f"{E:.6f}"])
    png_path = args.out / "envelope_error.png"
    _plot(table, png_path)
    print(f"wrote {csv_path} ({len(table.E_mm)} rows) and {png_path}")

    ok = True
    R_w, e_w, E_paper = WORKED_POINT
    E_w = table.error_at(R_w, e_w)
    pass_w = abs(E_w - E_paper) <= WORKED_POINT_TOL_MM
    ok &= pass_w
    print(
        f"[{'PASS' if pass_w else 'FAIL'}] worked point R = {R_w:g} mm, epsilon = {e_w:g} mm: "
        f"E = {E_w:.4f} mm (paper {E_paper} mm, tolerance {WORKED_POINT_TOL_MM} mm)"
    )
    sel = table.epsilon_mm <= CLAIM_EPSILON_MM
    worst = int(np.argmax(np.where(sel, table.E_mm, -np.inf)))
    pass_c = bool(np.all(table.E_mm[sel] < CLAIM_BOUND_MM))
    ok &= pass_c
    print(
        f"[{'PASS' if pass_c else 'FAIL'}] E < {CLAIM_BOUND_MM:g} mm for epsilon <= {CLAIM_EPSILON_MM:g} mm: "
        f"largest E = {table.E_mm[worst]:.4f} mm at R = {table.R_mm[worst]:g} mm, "
        f"epsilon = {table.epsilon_mm[worst]:g} mm"
    )
    bound = bool(np.all((table.E_mm >= -1e-6) & (table.E_mm <= table.epsilon_mm + 1e-6)))
    print(f"[{'PASS' if bound else 'FAIL'}] 0 <= E <= epsilon at every point")
    ok &= bound
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
