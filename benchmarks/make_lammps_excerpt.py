"""Write tests/data/lammps_excerpt.dump: 3 frames of the real run, the atoms of one corner.

The excerpt keeps the dump's own text lines (same columns, same number format) of
the atoms whose centre lies in ``x < 30, y < 30`` in the first kept frame, and
fixes ``NUMBER OF ATOMS``. Run from the repository root with the run's dump (not part of
the repository)::

    python benchmarks/make_lammps_excerpt.py PATH/TO/dump.biax.txt
"""

import sys
from pathlib import Path

DST = Path(__file__).resolve().parents[1] / "tests/data/lammps_excerpt.dump"
KEEP = {450000, 460000, 470000}


def main(src, dst=DST):
    lines = Path(src).read_text().splitlines()
    out, i, ids = [], 0, None
    while i < len(lines):
        step = int(lines[i + 1])
        n = int(lines[i + 3])
        head, body = lines[i : i + 9], lines[i + 9 : i + 9 + n]
        i += 9 + n
        if step not in KEEP:
            continue
        cols = head[8].split()[2:]
        ci, cx, cy = cols.index("id"), cols.index("x"), cols.index("y")
        if ids is None:
            ids = {ln.split()[ci] for ln in body if float(ln.split()[cx]) < 30 and float(ln.split()[cy]) < 30}
        kept = [ln for ln in body if ln.split()[ci] in ids]
        head[3] = str(len(kept))
        out += head + kept
    Path(dst).write_text("\n".join(out) + "\n")
    print(f"{dst}: {len(ids)} atoms x {len(KEEP)} frames, {Path(dst).stat().st_size} bytes")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit("usage: python benchmarks/make_lammps_excerpt.py PATH/TO/dump.biax.txt")
    main(sys.argv[1])
