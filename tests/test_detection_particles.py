"""Particle readers (LAMMPS dump, CSV, npz) and Gaussian coarse graining."""

import math
from pathlib import Path

import numpy as np
import pytest
from _detection_layouts import diagonal

from sbopt.detection.detect import detect
from sbopt.detection.particles import (
    ParticleError,
    ParticleFrame,
    Particles,
    coarse_grain,
    coarse_grain_frame,
    grid_for_box,
    read_lammps_dump,
    read_particles_csv,
    read_particles_npz,
)
from sbopt.detection.synthetic import sample_particles, synthetic_field

EXCERPT = Path(__file__).parent / "data" / "lammps_excerpt.dump"


def _frames_by_hand(path):
    """Second parser, by hand: {timestep: (columns, rows as lists of strings)}."""
    lines = path.read_text().splitlines()
    out, i = {}, 0
    while i < len(lines):
        step, n = int(lines[i + 1]), int(lines[i + 3])
        out[step] = (lines[i + 8].split()[2:], [ln.split() for ln in lines[i + 9 : i + 9 + n]])
        i += 9 + n
    return out


def test_read_excerpt():
    p = read_lammps_dump(EXCERPT)
    ref = _frames_by_hand(EXCERPT)
    assert [f.timestep for f in p.frames] == sorted(ref) == [450000, 460000, 470000]
    cols, rows = ref[460000]
    f = p.frames[1]
    assert f.n == len(rows) == 596
    rows = sorted(rows, key=lambda r: int(r[cols.index("id")]))  # the reader sorts by id
    for name, attr in (("x", f.x), ("vy", f.vy), ("radius", f.radius), ("mass", f.mass)):
        assert np.array_equal(attr, [float(r[cols.index(name)]) for r in rows])
    assert f.dump_box == (-10.0, 66.25, -10.0, 66.25)


def test_any_column_order_and_scaled_coordinates(tmp_path):
    ref = read_lammps_dump(EXCERPT)
    lines = EXCERPT.read_text().splitlines()
    out, i = [], 0
    while i < len(lines):
        n = int(lines[i + 3])
        cols = lines[i + 8].split()[2:]
        (xlo, xhi), (ylo, yhi) = [tuple(map(float, lines[i + 5 + k].split())) for k in range(2)]
        new = ["vy", "mass", "ys", "id", "vx", "radius", "xs"]
        out += lines[i : i + 8] + ["ITEM: ATOMS " + " ".join(new)]
        for ln in lines[i + 9 : i + 9 + n][::-1]:  # reversed atom order too
            d = dict(zip(cols, ln.split()))
            d["xs"] = repr((float(d["x"]) - xlo) / (xhi - xlo))
            d["ys"] = repr((float(d["y"]) - ylo) / (yhi - ylo))
            out.append(" ".join(d[c] for c in new))
        i += 9 + n
    (tmp_path / "s.dump").write_text("\n".join(out) + "\n")
    p = read_lammps_dump(tmp_path / "s.dump")
    for a, b in zip(p.frames, ref.frames):
        assert np.allclose(a.x, b.x, rtol=0, atol=1e-12) and np.allclose(a.y, b.y, rtol=0, atol=1e-12)
        assert np.array_equal(a.vx, b.vx) and np.array_equal(a.radius, b.radius)


@pytest.mark.parametrize("mutate, word", [
    (lambda s: s.replace("ITEM: ATOMS id radius mass x y vx vy", "ITEM: ATOMS id radius mass x y ux uy"), "vx vy"),
    (lambda s: "\n".join(s.splitlines()[:500]), "atom line"),
    (lambda s: "", "no frame"),
    (lambda s: s.replace("ITEM: TIMESTEP", "ITEM: TIMESTOP", 1), "TIMESTEP"),
    (lambda s: s.replace(" 0.0098788505 ", " nan ", 1), "finite"),
])
def test_bad_dumps(tmp_path, mutate, word):
    (tmp_path / "b.dump").write_text(mutate(EXCERPT.read_text()))
    with pytest.raises(ParticleError, match=word):
        read_lammps_dump(tmp_path / "b.dump")


def test_csv_and_npz(tmp_path):
    rng = np.random.default_rng(2)
    n = 30
    rows = ["frame,x,y,vx,vy,radius"]
    arr = rng.random((2, n, 5)) + 0.1
    for t in range(2):
        rows += [f"{t},{a},{b},{c},{d},{e}" for a, b, c, d, e in arr[t]]
    (tmp_path / "p.csv").write_text("\n".join(rows) + "\n")
    p = read_particles_csv(tmp_path / "p.csv")
    assert p.nt == 2 and np.allclose(p.frames[1].vx, arr[1, :, 2])
    assert np.allclose(p.frames[0].mass, arr[0, :, 4] ** 2)  # default mass: radius^2
    np.savez(tmp_path / "p.npz", x=arr[..., 0], y=arr[..., 1], vx=arr[..., 2], vy=arr[..., 3])
    q = read_particles_npz(tmp_path / "p.npz")
    assert q.nt == 2 and np.allclose(q.frames[0].vy, arr[0, :, 3]) and np.all(q.frames[0].mass == 1)
    np.savez(tmp_path / "e.npz", x=np.zeros(0), y=np.zeros(0), vx=np.zeros(0), vy=np.zeros(0))
    with pytest.raises(ParticleError, match="empty snapshot"):
        read_particles_npz(tmp_path / "e.npz")
    np.savez(tmp_path / "m.npz", x=arr[..., 0], y=arr[..., 1], vx=arr[..., 2], vy=arr[0, :, 3])
    with pytest.raises(ParticleError, match="shape of x"):
        read_particles_npz(tmp_path / "m.npz")
    (tmp_path / "c.csv").write_text("x,y,vx\n1,2,3\n")
    with pytest.raises(ParticleError, match=r"missing \['vy'\]"):
        read_particles_csv(tmp_path / "c.csv")


def test_frame_validation():
    with pytest.raises(ParticleError, match="particles.vy must have one value per particle"):
        ParticleFrame(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(2))
    with pytest.raises(ParticleError, match="radius must be > 0"):
        ParticleFrame(np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), radius=np.array([1.0, 0.0]))
    with pytest.raises(ParticleError, match="no snapshots"):
        Particles(())


def test_coarse_graining_against_direct_sums():
    """Second method: the kernel sums evaluated point by point with the 2-d Gaussian formula."""
    rng = np.random.default_rng(4)
    f = ParticleFrame(rng.random(40) * 3, rng.random(40) * 2, rng.normal(size=40), rng.normal(size=40),
                      mass=rng.random(40) + 0.5)
    x, y = grid_for_box((0, 3, 0, 2), 0.25)
    w = 0.3
    rho, vx, vy = coarse_grain_frame(f, w, x, y)
    for j, i in ((0, 0), (3, 5), (7, 11)):
        phi = np.exp(-((x[i] - f.x) ** 2 + (y[j] - f.y) ** 2) / (2 * w * w)) / (2 * math.pi * w * w)
        assert rho[j, i] == pytest.approx(np.sum(f.mass * phi), rel=1e-12)
        assert vx[j, i] == pytest.approx(np.sum(f.mass * f.vx * phi) / np.sum(f.mass * phi), rel=1e-10)
        assert vy[j, i] == pytest.approx(np.sum(f.mass * f.vy * phi) / np.sum(f.mass * phi), rel=1e-10)


def test_coarse_graining_identities():
    rng = np.random.default_rng(5)
    px, py = rng.random(200), rng.random(200)
    f = ParticleFrame(px, py, np.full(200, 0.7), np.full(200, -0.2), mass=rng.random(200) + 0.1)
    x, y = grid_for_box((-2, 3, -2, 3), 0.05)  # the grid extends 15 kernel widths past the particles
    rho, vx, vy = coarse_grain_frame(f, 0.1, x, y)
    mat = rho > 1e-6 * rho.max()  # where there is material (the rest is floored, see the module)
    assert mat.sum() > 1000
    assert np.allclose(vx[mat], 0.7, rtol=1e-12) and np.allclose(vy[mat], -0.2, rtol=1e-12)  # p / rho = v
    assert rho.sum() * 0.05 * 0.05 == pytest.approx(f.mass.sum(), rel=1e-9)  # mass conservation


def test_excerpt_coarse_grains():
    p = read_lammps_dump(EXCERPT)
    field = coarse_grain(p, kernel=1.5)
    assert field.nt == 3 and np.all(np.isfinite(field.vx))
    # the grid box is the intersection of the frames' disc extents
    ext = np.array([f.extent() for f in p.frames])
    assert field.x[0] > ext[:, 0].max() and field.x[-1] < ext[:, 1].min()
    # coarse-grained velocities are weighted means: within the particles' range
    v = np.concatenate([f.vx for f in p.frames])
    assert v.min() <= field.vx.min() and field.vx.max() <= v.max()


def test_particles_end_to_end():
    """Particles sampled from a synthetic diagonal, coarse-grained, detected at atan(Ly/Lx)."""
    doms, expected = diagonal(2.0, 1.0)
    f = synthetic_field(doms, (2.0, 1.0), 160, 80, width=0.02, seed=0)
    parts = sample_particles(f, 20000, seed=1)
    cg = coarse_grain(parts, kernel=0.02)
    assert detect(cg, segment=0.15).angle_deg == pytest.approx(expected, abs=1.0)
