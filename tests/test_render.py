"""Pictures and animations (pyhybrid.render, README "Pictures"): the core's position trace
against the collision's set-up and final state, the view geometry, the frame selection, and
images and animations of the requested size, also through ``python -m pyhybrid render``."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import pyhybrid as ph
from pyhybrid import core
from pyhybrid.__main__ import main
from pyhybrid.collision import _state
from pyhybrid.render import (
    COLOUR_NEGATIVE,
    COLOUR_POSITIVE,
    collision_frames,
    render_agglomerate,
    render_collision,
    view_rotation,
)

# --------------------------------------------------------------------------------------------
# the position trace of the core
# --------------------------------------------------------------------------------------------


def _raw(trace_every: int, mode: str = "paper") -> tuple[core.RawResult, ph.Agglomerate,
                                                        ph.Agglomerate]:  # fmt: skip
    a, b = ph.dimer(1.0), ph.dimer(1.0)
    rot = ph.random_rotation(np.random.default_rng(4))
    raw = core.collide_raw(ph.ContactParams(), _state(a), _state(b), 1.0, 0.8, rot, np.eye(3),
                           mode=mode, trace_every=trace_every, trace_positions=True)  # fmt: skip
    return raw, a, b


def test_first_trace_row_is_the_setup_of_section_7():
    raw, a, b = _raw(10)
    x0 = raw.trace_positions[0]
    com_a, com_b = x0[: a.size].mean(axis=0), x0[a.size :].mean(axis=0)
    # the CoMs start d_init apart along x, the total CoM at the origin
    assert np.allclose(com_b - com_a, [raw.stats["d_init"], 0.0, 0.0], atol=1e-12)
    assert np.allclose(x0.mean(axis=0), 0.0, atol=1e-12)
    # each body keeps its shape: pair distances of the input
    assert math.isclose(np.linalg.norm(x0[0] - x0[1]),
                        np.linalg.norm(a.positions[0] - a.positions[1]), rel_tol=1e-12)  # fmt: skip


def test_last_trace_row_is_the_final_state_when_every_step_is_traced():
    raw, _, _ = _raw(1)
    assert raw.trace_positions.shape == (raw.trace.shape[0], 4, 3)
    assert raw.trace.shape[0] == raw.stats["steps"] + 1  # the initial row and every step
    assert np.array_equal(raw.trace_positions[-1], raw.pos)


def test_trace_rows_follow_the_energy_trace_and_the_capacity():
    raw, _, _ = _raw(7)
    assert raw.trace_positions.shape[0] == raw.trace.shape[0] == raw.stats["steps"] // 7 + 1
    a, b = ph.dimer(1.0), ph.dimer(1.0)
    small = core.collide_raw(ph.ContactParams(), _state(a), _state(b), 1.0, 0.8, np.eye(3),
                             np.eye(3), trace_every=1, trace_capacity=5,
                             trace_positions=True)  # fmt: skip
    assert small.trace_positions.shape == (5, 4, 3)  # rows beyond the capacity are dropped


def test_collide_checks_the_trace_arguments():
    a, b = ph.dimer(1.0), ph.dimer(1.0)
    with pytest.raises(ValueError, match="trace_positions needs trace_every"):
        ph.collide(a, b, 1.0, trace_positions=True)
    with pytest.raises(ValueError, match="trace_capacity"):
        ph.collide(a, b, 1.0, trace_every=5, trace_capacity=0)
    res = ph.collide(a, b, 1.0, trace_every=5, trace_positions=True)
    assert res.trace_positions.shape == (len(res.trace), 4, 3)


# --------------------------------------------------------------------------------------------
# geometry and frames
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("elev, azim", [(25.0, -60.0), (0.0, 0.0), (90.0, 30.0), (-40, 200)])
def test_view_rotation_is_a_rotation_towards_the_viewer(elev, azim):
    r = view_rotation(elev, azim)
    assert np.allclose(r @ r.T, np.eye(3), atol=1e-12) and math.isclose(np.linalg.det(r), 1.0)
    e, a = math.radians(elev), math.radians(azim)
    towards = [math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)]
    assert np.allclose(r[2], towards, atol=1e-12)
    assert abs(r[0, 2]) < 1e-12  # the image's horizontal axis stays horizontal


def test_view_rotation_rejects_non_finite_angles():
    with pytest.raises(ValueError, match="elev_deg"):
        view_rotation(math.nan, 0.0)


def test_collision_frames_are_the_nearest_rows_to_equal_times():
    t = np.array([0.0, 1.0, 2.0, 2.5, 4.6, 7.0, 10.0])
    assert collision_frames(t, 3).tolist() == [0, 4, 6]  # 0, 5 (nearest: 4.6), 10
    assert collision_frames(t, 2, t_start=2.4, t_stop=6.5).tolist() == [3, 5]
    assert collision_frames(t, 5, t_start=-3.0, t_stop=99.0)[[0, -1]].tolist() == [0, 6]
    with pytest.raises(ValueError, match="n_frames"):
        collision_frames(t, 1)
    with pytest.raises(ValueError, match="empty"):
        collision_frames([], 4)


# --------------------------------------------------------------------------------------------
# images and animations
# --------------------------------------------------------------------------------------------


def _colour_fraction(img: Image.Image, colour: tuple[float, float, float]) -> float:
    """Fraction of pixels within the shading range of ``colour`` (same hue, any brightness)."""
    px = np.asarray(img.convert("RGB"), np.float64) / 255
    c = np.array(colour)
    dom = int(np.argmax(c))
    others = [k for k in range(3) if k != dom]
    mask = (px[..., dom] > px[..., others].max(axis=-1) + 0.15)
    return float(mask.mean())


def test_picture_has_the_requested_size_and_the_charge_colours(tmp_path: Path):
    out = render_agglomerate(ph.dimer(1.0), tmp_path / "dimer.png", width_px=320,
                             height_px=200, dpi=80)  # fmt: skip
    img = Image.open(out)
    assert img.format == "PNG" and img.size == (320, 200)
    # one positive and one negative sphere of the same size fill similar areas
    red, blue = _colour_fraction(img, COLOUR_POSITIVE), _colour_fraction(img, COLOUR_NEGATIVE)
    assert red > 0.05 and blue > 0.05 and 0.5 < red / blue < 2.0
    mono = Image.open(render_agglomerate(ph.monomer(1.0, -1), tmp_path / "m.png", width_px=64,
                                         height_px=64))  # fmt: skip
    assert _colour_fraction(mono, COLOUR_POSITIVE) == 0.0
    assert _colour_fraction(mono, COLOUR_NEGATIVE) > 0.3


def test_picture_rejects_bad_sizes(tmp_path: Path):
    with pytest.raises(ValueError, match="width_px"):
        render_agglomerate(ph.dimer(1.0), tmp_path / "x.png", width_px=3)
    with pytest.raises(ValueError, match="Agglomerate"):
        render_agglomerate("dimer", tmp_path / "x.png")  # type: ignore[arg-type]


def test_animation_of_a_collision(tmp_path: Path):
    out = tmp_path / "c.gif"
    res = render_collision(ph.dimer(1.0), ph.dimer(1.0), 1.0, out,
                           rng=np.random.default_rng(2), n_frames=12, width_px=160,
                           height_px=120, trace_every=10)  # fmt: skip
    img = Image.open(out)
    assert img.format == "GIF" and img.size == (160, 120)
    assert 2 <= img.n_frames <= 12
    assert res.trace_positions is not None and len(res.fragments) >= 1


def test_animation_rejects_bad_files_and_windows(tmp_path: Path):
    a, b = ph.dimer(1.0), ph.dimer(1.0)
    with pytest.raises(ValueError, match=r"\.gif"):
        render_collision(a, b, 1.0, tmp_path / "c.avi")
    with pytest.raises(ValueError, match="window"):
        render_collision(a, b, 1.0, tmp_path / "c.gif", window="middle")


# --------------------------------------------------------------------------------------------
# the command line
# --------------------------------------------------------------------------------------------


def _population(tmp_path: Path) -> Path:
    cfg = ph.KMCConfig(backend="merge", kernel="constant", constant_kernel=2000.0, n_dimers=12,
                       t_end_yr=0.05, charges=[1.0], populations=1, output_times_yr=2, seed=3,
                       checkpoint_every_collisions=0, checkpoint_every_seconds=0)  # fmt: skip
    out = tmp_path / "pop~0.h5"
    ph.evolve(cfg, 1.0, 0, out)
    return out


def test_render_command_writes_the_largest_agglomerate(tmp_path: Path, capsys):
    pop = _population(tmp_path)
    state = ph.read_population(pop).final_state()
    largest = max(a.size for a in state)
    assert main(["render", str(pop), "--out", str(tmp_path / "a.png"), "--width", "200",
                 "--height", "100"]) == 0  # fmt: skip
    assert f"agglomerate of {largest} particles" in capsys.readouterr().out
    assert Image.open(tmp_path / "a.png").size == (200, 100)
    assert main(["render", f"{pop}:0", "--out", str(tmp_path / "b.png")]) == 0
    assert f"agglomerate of {state[0].size} particles" in capsys.readouterr().out


def test_render_command_errors_name_the_problem(tmp_path: Path, capsys):
    pop = _population(tmp_path)
    assert main(["render", f"{pop}:999", "--out", str(tmp_path / "a.png")]) == 2
    assert "no index 999" in capsys.readouterr().err
    assert main(["render", "--out", str(tmp_path / "a.png")]) == 2
    assert "one or two population files" in capsys.readouterr().err
    assert main(["render", str(tmp_path / "none.h5"), "--out", str(tmp_path / "a.png")]) == 2


def test_render_command_animates_generated_agglomerates(tmp_path: Path, capsys):
    out = tmp_path / "g.gif"
    assert main(["render", "--generate", "3", "2", "--v", "1.2", "--frames", "6", "--width",
                 "96", "--height", "96", "--out", str(out)]) == 0  # fmt: skip
    assert "3 + 2 particles at v = 1.2 d/tau" in capsys.readouterr().out
    assert Image.open(out).size == (96, 96)

