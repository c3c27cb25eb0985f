"""Run a 2D biaxial test of polydisperse frictional discs in LAMMPS (GRANULAR) and write a run directory.

Model: ``pair_style gran/hooke/history kn kt=2/7 kn gamma_n gamma_t=gamma_n/2 mu 1``, discs
(``set density/disc 1``, ``fix nve/sphere disc``, ``enforce2d``), four plane walls
(``fix wall/gran/region`` on moving ``region plane``), the same contact law with the wall
friction. Python runs LAMMPS in chunks of ``steps_per_row`` steps (0.02 time units); between
chunks it sets each wall's velocity (the wall moves continuously) and records one row of
``walls.txt`` (wall forces averaged over the chunk by ``fix ave/time``).

Stages (``stage`` column of ``walls.txt``):

1. isotropic compaction, frictionless contacts and walls: all walls servo-controlled to
   ``pressure`` (fast closing while the stress is below 20 % of it);
2. friction on (grains ``mu_micro``, walls ``wall_friction_micro``), 5 time units of relaxation
   under the same servo;
3. shear: the walls normal to y move inward at the true strain rate ``strain_rate``
   (``Ly = Ly0 exp(-rate t)``), the walls normal to x are servo-controlled to ``sigma_xx =
   pressure``; the dump is written every ``dump_strain`` of axial strain.

Servo: a proportional-integral law on the outward velocity of each servo-controlled wall,
``v = v_ff + G (e + int e dt / tau_i)``, ``e = (sigma - pressure) / pressure``,
``G = pressure / (kn tau)``: a wall pressing on its layer of discs changes the stress at the
rate ``kn v`` (per unit length, mean diameter 1), so the error relaxes with the time ``tau``
(0.2 time units, ten chunks: stable with the one-chunk delay). The feed-forward ``v_ff`` is
the volume-conserving lateral velocity ``rate Lx / 2`` in the shearing stage (0 before), so the
integral term only has to learn the dilatancy. In the compaction, until the stress on a pair
of walls first reaches 50 % of the target, that pair closes at the strain rate 0.01 (at most
0.1 per wall). ``|v| <= 0.05``, without integration while clipped (anti-windup). The compaction ends when the mean error over the last unit
of time is below 1 % for both pairs.
"""

from __future__ import annotations

import ctypes
import math
import sys
import time
from pathlib import Path

import numpy as np

from sbopt.dem.params import SimParams
from sbopt.dem.rundir import count_frames, write_json
from sbopt.dem.series import HEADER
from sbopt.errors import InputError
from sbopt.tolerances import DEFAULT as TOLERANCES

__all__ = ["lammps_available", "require_lammps", "simulate", "INSTALL_HINT", "SERVO"]

INSTALL_HINT = 'pip install -e ".[dem]"  (or: pip install lammps mpich)'
SERVO = {"tau": 0.2, "tau_i": 1.0, "max_velocity": 0.05, "fast_rate": 0.01, "fast_velocity": 0.1, "fast_below": 0.5,
         "relax_time": 5.0, "compaction_tol": 0.01, "compaction_max_time": 400.0}
WALLS = ("xl", "xh", "yl", "yh")
_NORMAL = {"xl": (1, 0), "xh": (-1, 0), "yl": (0, 1), "yh": (0, -1)}


def _preload_mpi() -> None:
    """The PyPI ``lammps`` wheel links ``libmpi.so.12``; the ``mpich`` wheel puts it in ``sys.prefix/lib``."""
    for lib in ("libmpi.so.12", "libmpi.so"):
        p = Path(sys.prefix) / "lib" / lib
        if p.exists():
            try:
                ctypes.CDLL(str(p), mode=ctypes.RTLD_GLOBAL)
            except OSError:
                pass
            return


def lammps_available() -> tuple[bool, str]:
    """``(True, version)`` when the LAMMPS Python module loads with the GRANULAR package, else ``(False, why)``."""
    try:
        _preload_mpi()
        import lammps  # noqa: F401

        lmp = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
        try:
            if not lmp.has_package("GRANULAR"):
                return False, "the LAMMPS module has no GRANULAR package"
            return True, str(lmp.version())
        finally:
            lmp.close()
    except Exception as exc:  # ImportError, OSError of a missing shared library, ...
        return False, f"{type(exc).__name__}: {exc}"


def require_lammps() -> str:
    ok, what = lammps_available()
    if not ok:
        raise InputError(f"LAMMPS is not available ({what}); install it with: {INSTALL_HINT}")
    return what


def _initial_discs(p: SimParams):
    """Diameters and lattice positions (spacing 1.01 d_max, random sites) in a box of the aspect ratio."""
    rng = np.random.default_rng(p.seed)
    dmin, dmax = 1 - p.polydispersity / 2, 1 + p.polydispersity / 2
    d = rng.uniform(dmin, dmax, p.particles)
    a = 1.01 * dmax
    ny = nx = 0
    lx = math.sqrt(p.particles * a * a / (0.95 * p.aspect))
    while True:
        nx, ny = int(lx // a), int(lx * p.aspect // a)
        if nx * ny >= p.particles and nx >= 2 and ny >= 2:
            break
        lx *= 1.05
    sites = rng.choice(nx * ny, size=p.particles, replace=False)
    x = (sites % nx + 0.5) * a + (lx - nx * a) / 2
    y = (sites // nx + 0.5) * a + (lx * p.aspect - ny * a) / 2
    jitter = (a - d) / 2 * 0.9
    x = x + rng.uniform(-1, 1, p.particles) * jitter
    y = y + rng.uniform(-1, 1, p.particles) * jitter
    return d, x, y, (0.0, lx, 0.0, lx * p.aspect)


def _write_data(path: Path, d, x, y, sim_box) -> None:
    x0, x1, y0, y1 = sim_box
    lines = ["LAMMPS data file: sbopt simulate initial discs", "", f"{d.size} atoms", "1 atom types", "",
             f"{x0:.10g} {x1:.10g} xlo xhi", f"{y0:.10g} {y1:.10g} ylo yhi", "-0.5 0.5 zlo zhi", "", "Atoms # sphere", ""]
    lines += [f"{i + 1} 1 {d[i]:.10g} 1 {x[i]:.10g} {y[i]:.10g} 0" for i in range(d.size)]
    path.write_text("\n".join(lines) + "\n")


class _Biaxial:
    """The LAMMPS instance, the walls and the servo state."""

    def __init__(self, p: SimParams, out: Path):
        import lammps

        self.p, self.out = p, out
        self.lmp = lammps.lammps(cmdargs=["-log", str(out / "log.lammps"), "-screen", "none", "-nocite"])
        self.log = (out / "commands.lammps").open("w")
        self.rows = (out / "walls.txt").open("w")
        self.rows.write("# " + HEADER + "\n")
        self.n_rows = 0
        self.integral = {"x": 0.0, "y": 0.0}
        self.touched = {"x": False, "y": False}
        self.ref = None  # stage-3 reference lengths

    def cmd(self, text: str, record: bool = True) -> None:
        for line in text.strip().splitlines():
            line = line.strip()
            if line:
                if record:
                    self.log.write(line + "\n")
                self.lmp.command(line)

    def contact_args(self, mu: float) -> str:
        p = self.p
        return f"{p.kn:.10g} {2.0 / 7.0 * p.kn:.10g} {p.damping:.10g} {p.damping / 2:.10g} {mu:.10g} 1"

    def setup(self) -> None:
        p = self.p
        d, x, y, box = _initial_discs(p)
        self.pos = dict(zip(WALLS, box))
        self.pos0 = dict(self.pos)
        lx, ly = box[1], box[3]
        self.ref0 = (lx, ly)
        sim = (-0.6 * lx, 1.6 * lx, -0.3 * ly, 1.3 * ly)
        _write_data(self.out / "initial.data", d, x, y, sim)
        self.cmd(f"""
            units lj
            dimension 2
            atom_style sphere
            boundary f f p
            comm_modify vel yes
            newton off
            read_data {self.out / 'initial.data'}
            set type 1 density/disc 1.0
            neighbor {0.25 * (1 + p.polydispersity / 2):.6g} bin
            neigh_modify delay 0 every 1 check yes
            pair_style gran/hooke/history {self.contact_args(0.0)}
            pair_coeff * *
            timestep {p.timestep:.10g}
            fix integrate all nve/sphere disc
            fix twod all enforce2d
            compute ke all ke
            thermo_modify lost error
        """)
        for w in WALLS:
            self.cmd(f"variable d{w} equal 0.0")
            nx, ny = _NORMAL[w]
            at = (f"{self.pos[w]:.10g} 0 0" if w[0] == "x" else f"0 {self.pos[w]:.10g} 0")
            mv = "v_dxl NULL NULL".replace("xl", w) if w[0] == "x" else f"NULL v_d{w} NULL"
            self.cmd(f"region r{w} plane {at} {nx} {ny} 0 side in move {mv} units box")
        self.walls(0.0)
        c = p.steps_per_row
        self.cmd(f"fix avg all ave/time 1 {c} {c} " + " ".join(f"c_f{w} c_n{w}" for w in WALLS))
        self.vel = {w: 0.0 for w in WALLS}
        self.t_anchor = 0.0

    def walls(self, mu_w: float) -> None:
        for w in WALLS:
            self.cmd(f"fix w{w} all wall/gran/region hooke/history {self.contact_args(mu_w)} region r{w} contacts")
            k = 2 if w[0] == "x" else 3
            self.cmd(f"compute f{w} all reduce sum f_w{w}[{k}]")
            self.cmd(f"compute n{w} all reduce sum f_w{w}[1]")

    def rewall(self, mu_w: float) -> None:
        self.cmd("unfix avg")
        for w in WALLS:
            self.cmd(f"uncompute f{w}\nuncompute n{w}\nunfix w{w}")
        self.walls(mu_w)
        c = self.p.steps_per_row
        self.cmd(f"fix avg all ave/time 1 {c} {c} " + " ".join(f"c_f{w} c_n{w}" for w in WALLS))

    def now(self) -> float:
        return float(self.lmp.get_thermo("time"))

    def chunk(self, first: bool = False) -> dict:
        """Run one chunk with the current wall velocities; return the chunk-averaged stresses."""
        t = self.now()
        for w in WALLS:
            self.cmd(f"variable d{w} equal {self.pos[w] - self.pos0[w]:.12g}+({self.vel[w]:.12g})*(time-{t:.12g})",
                     record=first)
        c = self.p.steps_per_row
        if first:
            self.cmd(f"log {self.out / 'log.lammps'} append")
        self.cmd(f"run {c}" + ("" if first else " pre no post no"), record=first)
        if first:
            self.cmd("log none")  # the per-chunk runs would fill the log; the set-up is in it
        dt = c * self.p.timestep
        for w in WALLS:
            self.pos[w] += self.vel[w] * dt
        v = [float(self.lmp.extract_fix("avg", 0, 1, i)) for i in range(8)]
        f = dict(zip(WALLS, v[0::2]))
        n = dict(zip(WALLS, v[1::2]))
        lx, ly = self.pos["xh"] - self.pos["xl"], self.pos["yh"] - self.pos["yl"]
        return {"sxx": (f["xl"] - f["xh"]) / (2 * ly), "syy": (f["yl"] - f["yh"]) / (2 * lx),
                "ncx": n["xl"] + n["xh"], "ncy": n["yl"] + n["yh"], "lx": lx, "ly": ly}

    def servo(self, axis: str, sigma: float, dt: float, length: float, fast: bool, v_ff: float = 0.0) -> float:
        """Outward velocity of each wall normal to ``axis`` (PI law of the module docstring)."""
        s, p = SERVO, self.p
        e = (sigma - p.pressure) / p.pressure
        if fast and not self.touched[axis]:
            if sigma < s["fast_below"] * p.pressure:
                # one strain rate for both pairs (the aspect ratio is kept), at most fast_velocity per wall
                rate = min(s["fast_rate"], 2 * s["fast_velocity"] / max(self.ref0))
                return -rate * length / 2
            self.touched[axis] = True
        g = p.pressure / (p.kn * s["tau"])
        trial = self.integral[axis] + e * dt
        v = v_ff + g * (e + trial / s["tau_i"])
        if abs(v) <= s["max_velocity"]:  # anti-windup: no integration while the velocity is clipped
            self.integral[axis] = trial
        return float(np.clip(v, -s["max_velocity"], s["max_velocity"]))

    def set_velocities(self, vx: float, vy: float) -> None:
        """Outward velocities of the walls normal to x and to y."""
        self.vel = {"xl": -vx, "xh": vx, "yl": -vy, "yh": vy}

    def record(self, stage: int, r: dict) -> None:
        step = int(self.lmp.get_thermo("step"))
        ke = float(self.lmp.extract_compute("ke", 0, 0))  # total translational kinetic energy
        if self.ref is None:
            eyy = exx = 0.0
        else:
            eyy, exx = math.log(self.ref[1] / r["ly"]), math.log(self.ref[0] / r["lx"])
        self.rows.write(f"{stage} {step} {self.now():.6f} {eyy:.8f} {exx:.8f} "
                        + " ".join(f"{self.pos[w]:.8f}" for w in WALLS)
                        + f" {r['sxx']:.8g} {r['syy']:.8g} {int(round(r['ncx']))} {int(round(r['ncy']))} {ke:.6e}\n")
        self.n_rows += 1

    def stage_iso(self, stage: int, mu_w_time: float | None) -> int:
        """Stage 1 (``mu_w_time=None``: until the pressure is reached) or stage 2 (a fixed time)."""
        s, dt = SERVO, self.p.steps_per_row * self.p.timestep
        self.integral = {"x": 0.0, "y": 0.0}
        t_end = self.now() + (mu_w_time if mu_w_time is not None else s["compaction_max_time"])
        first, recent, window = True, [], max(1, int(round(1.0 / dt)))
        while self.now() < t_end - TOLERANCES.time:
            r = self.chunk(first=first)
            first = False
            self.record(stage, r)
            vx = self.servo("x", r["sxx"], dt, r["lx"], fast=stage == 1)
            vy = self.servo("y", r["syy"], dt, r["ly"], fast=stage == 1)
            self.set_velocities(vx, vy)
            if mu_w_time is None and all(self.touched.values()):
                recent = (recent + [(r["sxx"], r["syy"])])[-window:]
                m = np.mean(recent, axis=0) / self.p.pressure - 1
                if len(recent) == window and np.all(np.abs(m) < s["compaction_tol"]):
                    return 0
        if mu_w_time is None:
            raise RuntimeError(f"isotropic compaction did not reach the pressure within "
                               f"{s['compaction_max_time']:g} time units (last sxx {r['sxx']:.3g}, syy {r['syy']:.3g})")
        return 0

    def stage_shear(self, progress: bool) -> None:
        from tqdm import tqdm

        p, dt = self.p, self.p.steps_per_row * self.p.timestep
        self.ref = (self.pos["xh"] - self.pos["xl"], self.pos["yh"] - self.pos["yl"])
        self.integral["x"] = 0.0
        self.cmd(f"dump biax all custom {p.dump_steps} {self.out / 'dump.txt'} id radius mass x y vx vy omegaz fx fy")
        self.cmd("dump_modify biax sort id format float %.8g")
        n_chunks = p.shear_steps // p.steps_per_row
        r = {"sxx": p.pressure, "lx": self.ref[0], "ly": self.ref[1]}
        first = True
        with tqdm(total=n_chunks, desc="shear", unit="chunk", file=sys.stderr, disable=not progress) as bar:
            for _ in range(n_chunks):
                v_ff = p.strain_rate * r["lx"] / 2
                vx = self.servo("x", r["sxx"], dt, r["lx"], fast=False, v_ff=v_ff) if not first else v_ff
                self.set_velocities(vx, -p.strain_rate * r["ly"] / 2)
                r = self.chunk(first=first)
                first = False
                self.record(3, r)
                bar.update(1)
        self.cmd("undump biax")

    def close(self) -> None:
        self.rows.close()
        self.log.close()
        self.lmp.close()


def simulate(p: SimParams, out: str | Path, progress: bool = False) -> dict:
    """Run the three stages of the module docstring into the run directory ``out``; return run.json."""
    version = require_lammps()
    out = Path(out)
    if out.exists() and any(out.iterdir()):
        raise InputError(f"--out {out}: exists and is not empty (choose a new directory)")
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "inputs.json", {"parameters": p.to_dict(), "lammps_version": version, "servo": SERVO,
                                     "steps_per_row": p.steps_per_row, "dump_steps": p.dump_steps,
                                     "shear_steps": p.shear_steps, "inertial_number": p.inertial_number})
    t0, cpu0 = time.perf_counter(), time.process_time()
    try:
        return _run_stages(p, out, t0, cpu0, progress)
    except Exception as exc:  # the LAMMPS module raises plain Exception (lost atoms, bad command, ...)
        if not (type(exc) is Exception or type(exc).__module__.startswith("lammps")):
            raise
        raise RuntimeError(f"LAMMPS failed in {out}: {str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__}") from None


def _run_stages(p: SimParams, out: Path, t0: float, cpu0: float, progress: bool) -> dict:
    b = _Biaxial(p, out)
    try:
        b.setup()
        b.stage_iso(1, None)
        b.cmd(f"pair_style gran/hooke/history {b.contact_args(p.mu_micro)}\npair_coeff * *")
        b.rewall(p.wall_friction_micro)
        b.stage_iso(2, SERVO["relax_time"])
        start = {"aspect": (b.pos["yh"] - b.pos["yl"]) / (b.pos["xh"] - b.pos["xl"]),
                 "packing_fraction": float(np.sum(np.pi * b.lmp.numpy.extract_atom("radius") ** 2))
                 / ((b.pos["yh"] - b.pos["yl"]) * (b.pos["xh"] - b.pos["xl"]))}
        b.stage_shear(progress)
        rows = b.n_rows
    finally:
        b.close()
    run = {"status": "complete", "rows": rows, "frames": count_frames(out / "dump.txt"),
           "inertial_number": p.inertial_number, "start_of_shear": start,
           "wall_time_s": time.perf_counter() - t0, "cpu_time_s": time.process_time() - cpu0}
    write_json(out / "run.json", run)
    return run
