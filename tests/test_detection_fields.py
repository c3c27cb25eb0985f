"""VelocityField validation and .npz round trip."""

import numpy as np
import pytest

from sbopt.detection.fields import FieldError, VelocityField, load_field_npz, save_field_npz
from sbopt.errors import InputError

X = np.linspace(0.0, 2.0, 9)
Y = np.linspace(0.0, 1.0, 5)


def test_single_snapshot_gets_a_snapshot_axis():
    f = VelocityField(X, Y, np.zeros((5, 9)), np.ones((5, 9)))
    assert f.vx.shape == (1, 5, 9) and f.nt == 1
    assert f.dx == pytest.approx(0.25) and f.dy == pytest.approx(0.25)


@pytest.mark.parametrize(
    "vx, vy, word",
    [
        (np.zeros((5, 9)), np.zeros((5, 8)), "field.vy"),  # mismatched vx / vy
        (np.zeros((9, 5)), np.zeros((9, 5)), "field.vx"),  # transposed: (nx, ny)
        (np.zeros((2, 5, 9)), np.zeros((3, 5, 9)), "field.vy"),  # different nt
        (np.zeros((0, 5, 9)), np.zeros((0, 5, 9)), "no snapshots"),  # empty
        (np.zeros(9), np.zeros(9), "field.vx"),  # 1-d
    ],
)
def test_bad_shapes(vx, vy, word):
    with pytest.raises(FieldError, match=word):
        VelocityField(X, Y, vx, vy)


def test_nan_velocity_is_located():
    vy = np.zeros((2, 5, 9))
    vy[1, 3, 4] = np.nan
    with pytest.raises(FieldError, match=r"field.vy must be finite.*snapshot 1, row \(y index\) 3, column \(x index\) 4"):
        VelocityField(X, Y, np.zeros((2, 5, 9)), vy)


def test_grid_errors():
    bad = X.copy()
    bad[3] += 0.05
    with pytest.raises(FieldError, match="field.x must be a uniform grid"):
        VelocityField(bad, Y, np.zeros((5, 9)), np.zeros((5, 9)))
    with pytest.raises(FieldError, match="field.y must be strictly increasing"):
        VelocityField(X, Y[::-1], np.zeros((5, 9)), np.zeros((5, 9)))
    with pytest.raises(FieldError, match="at least 3"):
        VelocityField(X[:2], Y, np.zeros((5, 2)), np.zeros((5, 2)))


def test_errors_are_input_errors():
    assert issubclass(FieldError, InputError) and issubclass(FieldError, ValueError)


def test_npz_round_trip(tmp_path):
    rng = np.random.default_rng(3)
    f = VelocityField(X, Y, rng.normal(size=(3, 5, 9)), rng.normal(size=(3, 5, 9)))
    save_field_npz(tmp_path / "f.npz", f)
    g = load_field_npz(tmp_path / "f.npz")
    assert np.array_equal(g.vx, f.vx) and np.array_equal(g.vy, f.vy) and np.array_equal(g.x, f.x)
    np.savez(tmp_path / "bad.npz", x=X, y=Y, vx=f.vx)
    with pytest.raises(FieldError, match=r"missing \['vy'\]"):
        load_field_npz(tmp_path / "bad.npz")


def test_snapshot_selection():
    f = VelocityField(X, Y, np.arange(4)[:, None, None] * np.ones((4, 5, 9)), np.zeros((4, 5, 9)))
    assert f.snapshots(slice(1, 3)).nt == 2
    assert f.snapshots(2).vx[0, 0, 0] == 2.0
    with pytest.raises(FieldError, match="empty"):
        f.snapshots(slice(3, 1))
