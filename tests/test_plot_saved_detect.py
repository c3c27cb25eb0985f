"""``sbopt plot`` draws a saved ``sbopt detect`` result: its JSON keeps the folded C_I(alpha).
SECOND SOURCE: the curve in the JSON is the detection's own curve (the same numbers, rounded)."""

import json
from pathlib import Path

import numpy as np
from derivations import cli_run

DUMP = Path(__file__).parent / "data" / "lammps_excerpt.dump"


def test_saved_detection_is_drawn(tmp_path, capsys):
    code, out, err = cli_run(capsys, "detect", str(DUMP), "--segment", "6", "--kernel", "1.5", "--no-progress")
    assert code == 0 and err == ""
    d = json.loads(out)
    c = d["correlation"]
    assert len(c["angles_deg"]) == len(c["values"]) > 10
    ang = np.array(c["angles_deg"], float)
    assert np.all(np.diff(ang) > 0) and ang.min() >= 0 and ang.max() <= 90
    f = tmp_path / "det.json"
    f.write_text(out)
    code, out, err = cli_run(capsys, "plot", str(f), "--out", str(tmp_path / "fig"))
    assert code == 0 and err == "" and (tmp_path / "fig" / "correlation.png").stat().st_size > 1000
