import math

import pytest

from sbopt.scene import Box, Scene, SceneError


def test_wall_velocities_conserve_volume():
    # conventions: u_y = Ly |eps| / 2, u_x = Lx |eps| / 2, so 2 u_x Ly - 2 u_y Lx = 0
    s = Scene.from_aspect(0.7, mu=0.2, strain_rate=3.0, width=2.0)
    assert 2 * s.u_x * s.box.height - 2 * s.u_y * s.box.width == pytest.approx(0.0)
    assert s.u_y == pytest.approx(s.box.height * 3.0 / 2)
    assert s.wall_normal_velocity("top") == (1, -s.u_y)
    assert s.wall_normal_velocity("left") == (0, -s.u_x)


def test_round_trip_dict_and_toml(tmp_path):
    s = Scene.from_aspect(1.3, mu=0.226, wall_friction=0.12)
    assert Scene.from_dict(s.to_dict()) == s
    p = tmp_path / "s.toml"
    p.write_text("[scene]\n" + "\n".join(f"{k} = {v!r}" for k, v in s.to_dict().items()))
    assert Scene.from_toml(p) == s


def test_paper_scenes_load():
    import pathlib

    root = pathlib.Path(__file__).parents[1] / "models" / "scenes"
    fr = Scene.from_toml(root / "paper-frictional.toml")
    assert (fr.mu, fr.wall_friction) == (0.226, 0.12)
    fl = Scene.from_toml(root / "paper-frictionless.toml")
    assert fl.wall_friction == 0.0
    # its mu is the paper's formula applied to the measured s = 1.54
    assert fl.mu == pytest.approx(math.tan(math.asin(0.54 / 2.54)))


@pytest.mark.parametrize(
    "data, field",
    [
        ({"width": 0, "height": 1, "mu": 0.1}, "scene.width"),
        ({"width": 1, "height": -2, "mu": 0.1}, "scene.height"),
        ({"width": 1, "height": 1, "mu": -0.1}, "scene.mu"),
        ({"width": 1, "height": 1, "mu": float("nan")}, "scene.mu"),
        ({"width": 1, "height": 1, "mu": 0.1, "wall_friction": -1}, "scene.wall_friction"),
        ({"width": 1, "height": 1, "mu": 0.1, "sigma_xx": 0}, "scene.sigma_xx"),
        ({"width": 1, "height": 1, "mu": 0.1, "strain_rate": float("inf")}, "scene.strain_rate"),
        ({"width": "a", "height": 1, "mu": 0.1}, "scene.width"),
        ({"width": 1, "height": 1}, "scene.mu"),
        ({"width": 1, "height": 1, "mu": 0.1, "colour": 1}, "unknown"),
        ({"width": True, "height": 1, "mu": 0.1}, "scene.width"),
    ],
)
def test_bad_scene_names_field(data, field):
    with pytest.raises(SceneError, match=field):
        Scene.from_dict(data)


def test_frozen():
    b = Box(1.0, 2.0)
    with pytest.raises(Exception):
        b.width = 3.0  # type: ignore[misc]
