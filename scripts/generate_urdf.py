"""Regenerate the TACCS URDFs in ``taccs/data/urdf/`` (``urdf/`` links there) from Table A1 of the paper.

The table is ``taccs/description/table_a1.py``; the URDFs are package data (shipped in the wheel).

The checked-in URDFs must equal this script's output; ``tests/test_urdf.py`` checks it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from taccs.data import URDF_DIR
from taccs.description.urdf import write_urdfs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=URDF_DIR, help="output folder (default taccs/data/urdf/)")
    args = parser.parse_args()
    for path in write_urdfs(args.out):
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
