"""Write the DEM-format examples of tests/data from tests/data/lammps_excerpt.dump (real LAMMPS data).

- ``liggghts_excerpt.dump.gz``: the excerpt in LIGGGHTS ``dump custom`` columns
  (``id type x y z vx vy vz radius mass``), gzipped, plus a row of 40 wall particles
  of type 2 along ``y = 4`` moving with velocity (0, 0.05): ``--types 1`` must give
  back the excerpt.
- ``yade_excerpt.txt``: the first frame as a YADE-style text table with a
  header ``# id x y vx vy radius mass iter`` (one row per body, ``iter`` the step).

Run from the worktree root::

    python benchmarks/make_dem_examples.py
"""

import gzip
from pathlib import Path

DATA = Path(__file__).resolve().parents[1] / "tests" / "data"


def frames(text):
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        n = int(lines[i + 3])
        yield lines[i : i + 9], lines[i + 9 : i + 9 + n]
        i += 9 + n


def main():
    src = (DATA / "lammps_excerpt.dump").read_text()
    out, yade = [], ["# id x y vx vy radius mass iter"]
    for k, (head, body) in enumerate(frames(src)):
        cols = head[8].split()[2:]
        step = head[1]
        rows = []
        for ln in body:
            d = dict(zip(cols, ln.split()))
            rows.append(f"{d['id']} 1 {d['x']} {d['y']} 0 {d['vx']} {d['vy']} 0 {d['radius']} {d['mass']}")
            if k < 1:
                yade.append(f"{d['id']} {d['x']} {d['y']} {d['vx']} {d['vy']} {d['radius']} {d['mass']} {step}")
        walls = [f"{100000 + j} 2 {0.75 * j} 4.0 0 0 0.05 0 0.375 0.4" for j in range(40)]
        head = head[:3] + [str(len(rows) + len(walls))] + head[4:8] + ["ITEM: ATOMS id type x y z vx vy vz radius mass"]
        out += head + walls[:20] + rows + walls[20:]
    with gzip.open(DATA / "liggghts_excerpt.dump.gz", "wt", compresslevel=9) as fh:
        fh.write("\n".join(out) + "\n")
    (DATA / "yade_excerpt.txt").write_text("\n".join(yade) + "\n")
    for name in ("liggghts_excerpt.dump.gz", "yade_excerpt.txt"):
        print(name, (DATA / name).stat().st_size, "bytes")


if __name__ == "__main__":
    main()
