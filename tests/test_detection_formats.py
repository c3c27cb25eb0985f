"""DEM formats: gzipped and streamed LAMMPS dumps, LIGGGHTS dumps with wall particles, YADE tables.

Independent truth: tests/data/lammps_excerpt.dump (real LAMMPS output) read by a second parser
written here, and the LIGGGHTS / YADE examples made from it by benchmarks/make_dem_examples.py
(the same particles in other columns, plus wall particles of type 2).
"""

import gzip
import shutil
from pathlib import Path

import numpy as np
import pytest

from sbopt.detection.dumps import iter_lammps_frames, iter_table_frames, sniff_format
from sbopt.detection.particles import ParticleError, read_lammps_dump

DATA = Path(__file__).parent / "data"
EXCERPT = DATA / "lammps_excerpt.dump"


def _by_hand(path):
    """{timestep: {id: (x, y, vx, vy, radius)}} from the plain excerpt, parsed here."""
    lines = path.read_text().splitlines()
    out, i = {}, 0
    while i < len(lines):
        step, n = int(lines[i + 1]), int(lines[i + 3])
        cols = lines[i + 8].split()[2:]
        rows = [dict(zip(cols, ln.split())) for ln in lines[i + 9 : i + 9 + n]]
        out[step] = {int(r["id"]): tuple(float(r[k]) for k in ("x", "y", "vx", "vy", "radius")) for r in rows}
        i += 9 + n
    return out


def _same(frame, ref):
    ids = sorted(ref)
    want = np.array([ref[k] for k in ids])
    got = np.stack([frame.x, frame.y, frame.vx, frame.vy, frame.radius], 1)
    return got.shape == want.shape and np.array_equal(got, want)


def test_gzipped_dump_is_streamed_like_the_plain_one(tmp_path):
    gz = tmp_path / "d.dump.gz"
    with open(EXCERPT, "rb") as src, gzip.open(gz, "wb") as dst:
        shutil.copyfileobj(src, dst)
    ref = _by_hand(EXCERPT)
    frames = list(iter_lammps_frames(gz))
    assert [f.timestep for f in frames] == sorted(ref)
    assert all(_same(f, ref[f.timestep]) for f in frames)
    assert sniff_format(gz) == "lammps"


def test_streaming_is_lazy_and_a_truncated_frame_is_named(tmp_path):
    lines = EXCERPT.read_text().splitlines()
    cut = tmp_path / "cut.dump"
    cut.write_text("\n".join(lines[: len(lines) - 100]) + "\n")  # the third frame loses 100 atom lines
    it = iter_lammps_frames(cut)
    first = next(it)  # one frame is read before the rest of the file is touched
    assert first.timestep == 450000 and next(it).timestep == 460000
    with pytest.raises(ParticleError, match=r"frame 3 \(timestep 470000\): truncated frame: 496 atom line"):
        next(it)
    head = tmp_path / "head.dump"
    head.write_text("\n".join(lines[: 2 * (9 + 596) + 4]) + "\n")  # the file ends inside frame 3's header
    with pytest.raises(ParticleError, match="frame 3: truncated frame header"):
        read_lammps_dump(head)


def test_liggghts_dump_with_walls_and_types():
    path = DATA / "liggghts_excerpt.dump.gz"
    ref = _by_hand(EXCERPT)
    all_frames = list(iter_lammps_frames(path))
    assert all(f.n == len(ref[f.timestep]) + 40 for f in all_frames)
    grains = list(iter_lammps_frames(path, types={1}))
    assert all(_same(f, ref[f.timestep]) for f in grains)
    walls = list(iter_lammps_frames(path, types={2}))
    assert all(f.n == 40 and np.all(f.vy == 0.05) for f in walls)
    with pytest.raises(ParticleError, match="--types needs a 'type' column"):
        next(iter_lammps_frames(EXCERPT, types={1}))
    with pytest.raises(ParticleError, match="no particle has a type"):
        next(iter_lammps_frames(path, types={7}))


def test_yade_table():
    path = DATA / "yade_excerpt.txt"
    assert sniff_format(path) == "table"
    frames = list(iter_table_frames(path))
    ref = _by_hand(EXCERPT)
    assert len(frames) == 1 and frames[0].timestep == 450000 and _same(frames[0], ref[450000])


def test_table_errors(tmp_path):
    bad = tmp_path / "t.txt"
    bad.write_text("x y vx\n1 2 3\n")
    with pytest.raises(ParticleError, match=r"missing \['vy'\]"):
        list(iter_table_frames(bad))
    bad.write_text("x,y,vx,vy,frame\n1,2,3,4,0\n1,2,3,4,1\n1,2,3\n")
    with pytest.raises(ParticleError, match="frame 2: expected 5 columns, got 3"):
        list(iter_table_frames(bad))
    two = tmp_path / "two.txt"
    two.write_text("x,y,vx,vy,step\n1,2,3,4,10\n2,2,3,4,10\n1,2,3,4,20\n")
    assert [(f.timestep, f.n) for f in iter_table_frames(two)] == [(10, 2), (20, 1)]


def test_streamed_blocks_stay_bounded(monkeypatch):
    """More frames than MAX_SNAPSHOT_BLOCKS: consecutive frames are paired; the pooled sums are unchanged."""
    from sbopt.detection import stream

    frames = list(iter_lammps_frames(EXCERPT)) * 3  # 9 frames
    kw = dict(segment=6.0, kernel=1.5, n_boot=10, width=False, step_deg=5.0)
    full = stream.detect_frames(frames, **kw)
    monkeypatch.setattr(stream, "MAX_SNAPSHOT_BLOCKS", 2)
    small = stream.detect_frames(frames, **kw)
    assert full.curve.n_snapshots == 9 and small.curve.n_snapshots <= 3
    assert small.info["frames"] == full.info["frames"] == 9
    assert np.allclose(small.curve.folded_sums, full.curve.folded_sums, rtol=1e-12)
    assert small.angle_deg == pytest.approx(full.angle_deg, abs=1e-6)  # same sums up to summation order
