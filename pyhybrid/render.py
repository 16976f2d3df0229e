"""Pictures of agglomerates and animations of collisions (issue 11, README "Pictures").

Spheres of diameter d (physics.md section 0) are drawn in orthographic projection along a
viewing direction given by an elevation and an azimuth (the conventions of matplotlib's 3D
axes), back to front (for equal spheres that barely overlap, painting in the order of their
centres' depth is exact).  Each sphere is shaded by a few concentric discs that brighten
towards a highlight offset to the upper left, and coloured by its charge sign: red for
+q, blue for -q.  The still image and the animation frames are drawn by matplotlib and
encoded by its writers (Pillow for PNG and GIF, ffmpeg for MP4 when installed).

An animation replays a collision from the core's position trace (:func:`pyhybrid.collide`
with ``trace_positions``): positions every ``trace_every`` steps of the resolved DEM, copied
by the core into a buffer allocated once before the collision.  The collision runs in paper
mode without freezing (physics.md section 6) so that every particle is resolved at every
step; frames are the trace rows nearest to equally spaced times.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .agglomerate import RADIUS, Agglomerate
from .collision import CollisionResult, collide
from .params import ContactParams

__all__ = [
    "ANIMATION_FORMATS",
    "collision_frames",
    "render_agglomerate",
    "render_collision",
    "view_rotation",
]

#: Face colours of positive and negative particles (RGB in [0, 1]).
COLOUR_POSITIVE = (0.84, 0.19, 0.15)
COLOUR_NEGATIVE = (0.17, 0.40, 0.78)
#: Shading discs per sphere: radius fraction, offset towards the light (fraction of R) and
#: blend towards white (> 0) or black (< 0) of each disc, drawn in this order.
SHADING = ((1.00, 0.00, -0.45), (0.86, 0.10, -0.22), (0.70, 0.20, 0.00),
           (0.50, 0.30, 0.18), (0.30, 0.40, 0.40), (0.12, 0.48, 0.70))  # fmt: skip
#: Direction of the highlight in the image plane (upper left).
LIGHT = np.array([-1.0, 1.0]) / math.sqrt(2.0)
#: Memory for the position trace of an animation [bytes].
TRACE_BYTES = 200e6
#: Suffix of an animation file -> matplotlib writer.
ANIMATION_FORMATS = {".gif": "pillow", ".mp4": "ffmpeg"}

FloatArray = NDArray[np.float64]


def view_rotation(elev_deg: float = 25.0, azim_deg: float = -60.0) -> FloatArray:
    """Rotation whose rows are the image axes (right, up) and the direction towards the
    viewer, for a view from elevation ``elev_deg`` and azimuth ``azim_deg`` [degrees]."""
    for name, val in (("elev_deg", elev_deg), ("azim_deg", azim_deg)):
        if not math.isfinite(float(val)):
            raise ValueError(f"{name} must be finite, got {val!r}")
    e, a = math.radians(float(elev_deg)), math.radians(float(azim_deg))
    towards = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    right = np.array([-math.sin(a), math.cos(a), 0.0])
    up = np.cross(towards, right)
    return np.array([right, up, towards])


def _shade(colour: tuple[float, float, float], blend: float) -> tuple[float, float, float]:
    target = 1.0 if blend > 0 else 0.0
    w = abs(blend)
    r, g, b = ((1 - w) * c + w * target for c in colour)
    return (r, g, b)


def _draw_spheres(ax: object, positions: FloatArray, signs: FloatArray,
                  rotation: FloatArray) -> None:  # fmt: skip
    """Shaded discs of the spheres at ``positions`` [d] on matplotlib axes ``ax``."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    x = positions @ rotation.T  # image x, image y, depth towards the viewer
    order = np.argsort(x[:, 2], kind="stable")  # far spheres first
    patches, colours = [], []
    for k in order:
        base = COLOUR_POSITIVE if signs[k] > 0 else COLOUR_NEGATIVE
        for frac, off, blend in SHADING:
            centre = x[k, :2] + off * RADIUS * LIGHT
            patches.append(Circle((float(centre[0]), float(centre[1])), frac * RADIUS))
            colours.append(_shade(base, blend))
    ax.add_collection(PatchCollection(patches, facecolors=colours, edgecolors="none"))  # type: ignore[attr-defined]


def _figure(width_px: int, height_px: int, dpi: int) -> tuple[object, object]:
    from matplotlib.figure import Figure

    for name, val in (("width_px", width_px), ("height_px", height_px), ("dpi", dpi)):
        if not isinstance(val, (int, np.integer)) or val < 16:
            raise ValueError(f"{name} must be an integer >= 16, got {val!r}")
    fig = Figure(figsize=(width_px / dpi, height_px / dpi), dpi=dpi, facecolor="white")
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_axis_off()
    ax.set_aspect("equal")
    return fig, ax


def _frame_limits(ax: object, points: FloatArray, width_px: int, height_px: int) -> None:
    """Axis limits that show every sphere centred at the image points (n, 2) with a margin."""
    lo, hi = points.min(axis=0) - 1.5 * RADIUS, points.max(axis=0) + 1.5 * RADIUS
    centre, half = (lo + hi) / 2, (hi - lo) / 2
    aspect = width_px / height_px
    half_x = max(half[0], half[1] * aspect)
    half_y = half_x / aspect
    ax.set_xlim(centre[0] - half_x, centre[0] + half_x)  # type: ignore[attr-defined]
    ax.set_ylim(centre[1] - half_y, centre[1] + half_y)  # type: ignore[attr-defined]


def render_agglomerate(agg: Agglomerate, out: str | Path, *, width_px: int = 800,
                       height_px: int = 800, dpi: int = 100, elev_deg: float = 25.0,
                       azim_deg: float = -60.0) -> Path:  # fmt: skip
    """Draw an agglomerate to an image file (PNG, or any format matplotlib writes).

    Parameters
    ----------
    agg : Agglomerate
        The agglomerate (positions [d] about its centre of mass).
    out : path
        Image file; its suffix selects the format.
    width_px, height_px, dpi : int
        Image size [pixels] and resolution [dots per inch]; the file has exactly this size.
    elev_deg, azim_deg : float
        Viewing direction [degrees] (:func:`view_rotation`).

    Returns
    -------
    Path
        The file written.
    """
    if not isinstance(agg, Agglomerate):
        raise ValueError(f"agg must be an Agglomerate, got {type(agg).__name__}")
    out = Path(out)
    rot = view_rotation(elev_deg, azim_deg)
    fig, ax = _figure(width_px, height_px, dpi)
    _draw_spheres(ax, agg.positions, agg.signs, rot)
    _frame_limits(ax, agg.positions @ rot[:2].T, width_px, height_px)
    fig.savefig(out, dpi=dpi)  # type: ignore[attr-defined]
    return out


def collision_frames(times: ArrayLike, n_frames: int, t_start: float = 0.0,
                     t_stop: float = math.inf) -> NDArray[np.intp]:  # fmt: skip
    """Indices of the trace rows nearest to ``n_frames`` equally spaced times from
    ``t_start`` to ``t_stop`` [tau], both clipped to the trace (repeated rows removed)."""
    t = np.asarray(times, np.float64).ravel()
    if t.size == 0:
        raise ValueError("the trace is empty")
    if not isinstance(n_frames, (int, np.integer)) or n_frames < 2:
        raise ValueError(f"n_frames must be an integer >= 2, got {n_frames!r}")
    t0 = min(max(float(t_start), float(t[0])), float(t[-1]))
    t1 = max(min(float(t_stop), float(t[-1])), t0)
    want = np.linspace(t0, t1, int(n_frames))
    idx = np.clip(np.searchsorted(t, want), 0, t.size - 1)
    prev = np.clip(idx - 1, 0, t.size - 1)
    idx = np.where(np.abs(t[prev] - want) < np.abs(t[idx] - want), prev, idx)
    return np.unique(idx)


def render_collision(a: Agglomerate, b: Agglomerate, v: float, out: str | Path, *,
                     rng: np.random.Generator | None = None,
                     params: ContactParams | None = None, n_frames: int = 120, fps: int = 24,
                     window: str = "contact", trace_every: int = 20, width_px: int = 640,
                     height_px: int = 480, dpi: int = 100, elev_deg: float = 25.0,
                     azim_deg: float = -60.0) -> CollisionResult:  # fmt: skip
    """Simulate one collision (:func:`pyhybrid.collide`, paper mode without freezing) and
    write it as an animation (GIF, or MP4 if ffmpeg is installed).

    Parameters
    ----------
    a, b : Agglomerate
        The colliding agglomerates.
    v : float
        Free relative speed [d/tau] (physics.md section 7).
    out : path
        ``.gif`` or ``.mp4`` (:data:`ANIMATION_FORMATS`).
    rng : numpy.random.Generator, optional
        Impact parameter and orientations (as in :func:`pyhybrid.collide`; default: head-on,
        unrotated).
    params : ContactParams, optional
        Contact laws (Table 1 defaults); freezing is switched off for the picture.
    n_frames, fps : int
        Frames of the animation and frames per second.
    window : {"contact", "all"}
        "contact": from the time the bodies travel one sum of their extents before first
        contact to half that span after t_r (physics.md section 7), or to the end if t_r
        was not reached; "all": the whole collision from d_init to its end.
    trace_every : int
        DEM steps between recorded positions.
    width_px, height_px, dpi, elev_deg, azim_deg
        Frame size [pixels], resolution and viewing direction (:func:`render_agglomerate`).

    Returns
    -------
    CollisionResult
        The simulated collision, with its trace and positions.
    """
    from matplotlib import animation

    out = Path(out)
    writer_name = ANIMATION_FORMATS.get(out.suffix.lower())
    if writer_name is None:
        raise ValueError(f"animation file must end in one of {sorted(ANIMATION_FORMATS)}, "
                         f"got {out.name!r}")  # fmt: skip
    if not animation.writers.is_available(writer_name):
        raise ValueError(f"writing {out.suffix} needs the {writer_name!r} movie writer, which is "
                         "not installed; write a .gif instead")  # fmt: skip
    if window not in ("contact", "all"):
        raise ValueError(f"window must be 'contact' or 'all', got {window!r}")
    if not isinstance(fps, (int, np.integer)) or fps < 1:
        raise ValueError(f"fps must be a positive integer, got {fps!r}")
    params = replace(params or ContactParams(), freezing=False)
    capacity = max(2 * int(n_frames), int(TRACE_BYTES // (24 * (a.size + b.size))))
    res = collide(a, b, v, rng=rng, params=params, mode="paper", trace_every=trace_every,
                  trace_positions=True, trace_capacity=capacity)  # fmt: skip
    assert res.trace is not None and res.trace_positions is not None
    if res.trace.shape[0] == capacity:
        raise ValueError(f"the collision took more than {capacity} x trace_every = "
                         f"{capacity * trace_every} steps; raise trace_every")  # fmt: skip
    times = res.trace["t"].to_numpy()
    t_start, t_stop = 0.0, math.inf
    t_touch, t_r = res.stats["first_contact_time"], res.stats["recede_time"]
    if window == "contact" and math.isfinite(t_touch):
        t_start = t_touch - (a.extent + b.extent) / max(res.stats["v_init"], 1e-12)
        if math.isfinite(t_r):
            t_stop = t_r + 0.5 * (t_r - t_start)
    rows = collision_frames(times, n_frames, t_start, t_stop)
    frames = res.trace_positions[rows]
    signs = np.concatenate([a.signs, b.signs])
    rot = view_rotation(elev_deg, azim_deg)
    fig, ax = _figure(width_px, height_px, dpi)
    _frame_limits(ax, (frames @ rot[:2].T).reshape(-1, 2), width_px, height_px)
    label = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top",  # type: ignore[attr-defined]
                    fontsize=9, family="monospace")  # fmt: skip

    def draw(k: int) -> list[object]:
        for coll in list(ax.collections):  # type: ignore[attr-defined]
            coll.remove()
        _draw_spheres(ax, frames[k], signs, rot)
        label.set_text(f"t = {times[rows[k]]:7.2f} tau")
        return []

    anim = animation.FuncAnimation(fig, draw, frames=len(rows), blit=False)  # type: ignore[arg-type]
    anim.save(out, writer=animation.writers[writer_name](fps=int(fps)), dpi=dpi)
    return res
