"""The camera both renderers share: matplotlib's ``(elev, azim)`` angles and an up axis.

The PNG renderer (:mod:`experiments.report.render`) and the interactive view
(:mod:`experiments.report.view3d`) place their cameras from the same angles, so a mesh is seen
from the same side in a figure and in the report.
"""

from __future__ import annotations

import numpy as np

__all__ = ["view_direction", "view_frame", "up_rotation", "plotly_camera"]


def view_direction(view: tuple[float, float]) -> np.ndarray:
    """Unit vector from the scene towards the camera for matplotlib's ``(elev, azim)``."""
    e, a = np.radians(view[0]), np.radians(view[1])
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def view_frame(view: tuple[float, float]) -> np.ndarray:
    """Rows: screen right, screen up, and towards the camera, for ``(elev, azim)`` in degrees.

    The convention is matplotlib's ``view_init``: ``azim = 0, elev = 0`` looks along −x with
    +y to the right and +z up.
    """
    a = np.radians(view[1])
    eye = view_direction(view)
    right = np.array([-np.sin(a), np.cos(a), 0.0])
    up = np.cross(eye, right)
    return np.stack([right, up, eye])


def up_rotation(up: str) -> np.ndarray:
    """Rotation taking model axis ``up`` to the vertical (z) axis."""
    rots = {
        "z": np.eye(3),
        "y": np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]]),
        "x": np.array([[0, 1.0, 0], [0, 0, 1.0], [1.0, 0, 0]]),
    }
    if up not in rots:
        raise ValueError(f"up must be 'x', 'y' or 'z', got {up!r}")
    return rots[up]


def plotly_camera(view: tuple[float, float]) -> dict:
    """plotly's scene camera for matplotlib's ``(elev, azim)``, z up."""
    eye = view_direction(view) * 2.1  # far enough to see the whole shape
    return {"eye": dict(zip("xyz", map(float, eye), strict=True)), "up": {"x": 0, "y": 0, "z": 1}}


def plotly_layout(view: tuple[float, float], height: int, buttons: list, revision: str) -> dict:
    """The report's 3-D figure layout: hidden axes, the camera of ``view``, a legend at the
    bottom left and a drop-down of ``buttons``; ``revision`` keeps the user's camera across
    restyles."""
    hidden = dict(visible=False, showbackground=False)
    return dict(
        height=height,
        margin=dict(l=0, r=0, t=40, b=0),
        paper_bgcolor="white",
        scene=dict(
            xaxis=hidden,
            yaxis=hidden,
            zaxis=hidden,
            aspectmode="data",
            camera=plotly_camera(view),
            dragmode="turntable",
        ),
        legend=dict(
            x=0.0, y=0.0, xanchor="left", yanchor="bottom", bgcolor="rgba(255,255,255,0.7)"
        ),
        updatemenus=[
            dict(buttons=buttons, direction="down", x=0.0, y=1.0, xanchor="left", yanchor="top")
        ],
        uirevision=revision,
    )
