"""Object kinds of the suite, built from primitives: their MJCF bodies and the geometry predicates need.

Every kind's body origin sits on the table top (z = 0) at the object's centre, except blocks and cylinders
whose origin is their centre of mass. Sizes are in metres.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

COLORS = {
    "red": (0.85, 0.15, 0.15), "green": (0.2, 0.7, 0.25), "blue": (0.2, 0.35, 0.85),
    "yellow": (0.95, 0.8, 0.15), "purple": (0.55, 0.3, 0.75), "orange": (0.95, 0.5, 0.1),
    "white": (0.92, 0.92, 0.9), "grey": (0.55, 0.55, 0.58), "brown": (0.55, 0.36, 0.2),
    "black": (0.15, 0.15, 0.17), "pink": (0.95, 0.55, 0.7), "cyan": (0.2, 0.75, 0.8),
}
BURNER_OFF, BURNER_ON = (0.25, 0.25, 0.27), (0.95, 0.3, 0.1)
DRAWER_TRAVEL = 0.15  # drawer slide range (m)
KNOB_RANGE = 1.6  # knob hinge range (rad)
PLATE_RADIUS = 0.07
DRAWER_HANDLE = (0.0, -0.135, 0.05)  # grasp point on the drawer handle, in the drawer frame (m)
HANDLE_REACH = 0.025  # the handle sticks out this far beyond DRAWER_HANDLE (m)


@dataclass(frozen=True)
class Area:
    """A horizontal area in a body's frame: a circle (radius) or an axis-aligned box (half x, half y)."""

    shape: str  # "circle" or "box"
    size: tuple[float, ...]
    center: tuple[float, float] = (0.0, 0.0)
    z_low: float = 0.0  # floor (containers) or top surface (supports), in the body frame
    z_high: float = 0.0  # rim height (containers); unused for supports

    def contains(self, xy: np.ndarray, margin: float = 0.0) -> bool:
        """Whether the point xy (body frame) lies inside the area shrunk by `margin`."""
        d = np.asarray(xy, dtype=float) - np.asarray(self.center)
        if self.shape == "circle":
            return bool(np.hypot(*d) <= self.size[0] - margin)
        return bool(abs(d[0]) <= self.size[0] - margin and abs(d[1]) <= self.size[1] - margin)


@dataclass(frozen=True)
class Kind:
    """What the simulator, the init-state sampler, the predicates and the experts know about one kind."""

    name: str
    build: Callable[[str, tuple[float, float, float]], str]  # (body name, rgb) -> MJCF body
    default_color: str
    movable: bool  # a free body (else a fixture posed through mocap)
    footprint: float  # radius used for non-overlapping placement (includes a margin for the fingers)
    radius: float  # radius of the object's own horizontal extent
    rest_z: float  # body origin height when resting upright on the table
    bottom: float  # distance from the body origin down to the object's lowest point
    grasp_z: float = 0.0  # gripper-centre height above the body origin for a grasp
    yaw_period: float = 0.0  # symmetry of the grasp around z (0: no grasp)
    support: Area | None = None  # where things can be put On it
    container: Area | None = None  # where things can be put In it
    container_body: str = ""  # suffix of the body whose frame `container` is given in
    drawer: bool = False
    knob: bool = False


def _rgba(rgb: tuple[float, float, float], a: float = 1.0) -> str:
    return f"{rgb[0]:.3f} {rgb[1]:.3f} {rgb[2]:.3f} {a}"


def _block(name: str, rgb: tuple) -> str:
    return (f'<body name="{name}" pos="0 0 0.02"><freejoint name="{name}/free"/>'
            f'<geom type="box" size="0.02 0.02 0.02" mass="0.05" rgba="{_rgba(rgb)}"/></body>')


def _cylinder(name: str, rgb: tuple) -> str:
    return (f'<body name="{name}" pos="0 0 0.035"><freejoint name="{name}/free"/>'
            f'<geom type="cylinder" size="0.02 0.035" mass="0.05" rgba="{_rgba(rgb)}"/></body>')


def _plate(name: str, rgb: tuple) -> str:
    return (f'<body name="{name}" pos="0 0 0.006"><freejoint name="{name}/free"/>'
            f'<geom type="cylinder" size="{PLATE_RADIUS} 0.006" mass="0.3" rgba="{_rgba(rgb)}"/></body>')


def _bowl(name: str, rgb: tuple) -> str:
    walls = "".join(
        f'<geom type="box" size="0.004 0.018 0.02" pos="{0.04 * np.cos(a):.4f} {0.04 * np.sin(a):.4f} 0.024" '
        f'euler="0 0 {a:.4f}" mass="0.008" rgba="{_rgba(rgb)}"/>'
        for a in np.arange(8) * np.pi / 4)
    return (f'<body name="{name}"><freejoint name="{name}/free"/>'
            f'<geom type="cylinder" size="0.042 0.004" pos="0 0 0.004" mass="0.02" rgba="{_rgba(rgb)}"/>'
            f'{walls}</body>')


def _basket(name: str, rgb: tuple) -> str:
    c = _rgba(rgb)
    return (f'<body name="{name}" mocap="true">'
            f'<geom type="box" size="0.09 0.09 0.004" pos="0 0 0.004" rgba="{c}"/>'
            f'<geom type="box" size="0.004 0.09 0.03" pos="0.086 0 0.034" rgba="{c}"/>'
            f'<geom type="box" size="0.004 0.09 0.03" pos="-0.086 0 0.034" rgba="{c}"/>'
            f'<geom type="box" size="0.09 0.004 0.03" pos="0 0.086 0.034" rgba="{c}"/>'
            f'<geom type="box" size="0.09 0.004 0.03" pos="0 -0.086 0.034" rgba="{c}"/></body>')


def _mat(name: str, rgb: tuple) -> str:
    return (f'<body name="{name}" mocap="true"><geom type="box" size="0.07 0.07 0.0005" pos="0 0 0.0005" '
            f'contype="0" conaffinity="0" rgba="{_rgba(rgb)}"/></body>')


def _cabinet(name: str, rgb: tuple) -> str:
    c, d = _rgba(rgb), _rgba(tuple(0.8 * v for v in rgb))
    hx, hy, hz = DRAWER_HANDLE
    shell = (f'<geom type="box" size="0.005 0.1 0.07" pos="-0.105 0 0.07" rgba="{c}"/>'
             f'<geom type="box" size="0.005 0.1 0.07" pos="0.105 0 0.07" rgba="{c}"/>'
             f'<geom type="box" size="0.1 0.005 0.07" pos="0 0.095 0.07" rgba="{c}"/>'
             f'<geom type="box" size="0.11 0.1 0.005" pos="0 0 0.135" rgba="{c}"/>'
             f'<geom type="box" size="0.1 0.095 0.005" pos="0 0 0.005" rgba="{c}"/>')
    drawer = (f'<body name="{name}/drawer" pos="0 0 0.01">'
              f'<joint name="{name}/slide" type="slide" axis="0 -1 0" range="0 {DRAWER_TRAVEL}" damping="2" '
              f'frictionloss="0.3" armature="0.05"/>'
              f'<geom type="box" size="0.095 0.09 0.004" pos="0 0 0.004" mass="0.2" rgba="{d}"/>'
              f'<geom type="box" size="0.1 0.005 0.05" pos="0 -0.095 0.05" mass="0.1" rgba="{d}"/>'
              f'<geom type="box" size="0.095 0.004 0.035" pos="0 0.085 0.035" mass="0.05" rgba="{d}"/>'
              f'<geom type="box" size="0.004 0.088 0.035" pos="0.091 0 0.035" mass="0.05" rgba="{d}"/>'
              f'<geom type="box" size="0.004 0.088 0.035" pos="-0.091 0 0.035" mass="0.05" rgba="{d}"/>'
              f'<geom type="box" size="0.01 0.03 0.012" pos="{hx} {hy + HANDLE_REACH - 0.03} {hz}" mass="0.02" '
              f'rgba="0.2 0.2 0.2 1"/>'
              f'</body>')
    return f'<body name="{name}" mocap="true">{shell}{drawer}</body>'


def _stove(name: str, rgb: tuple) -> str:
    knob = (f'<body name="{name}/knob" pos="0.055 -0.06 0.03">'
            f'<joint name="{name}/hinge" type="hinge" axis="0 0 1" range="0 {KNOB_RANGE}" damping="0.02" '
            f'frictionloss="0.02" armature="0.001"/>'
            f'<geom type="cylinder" size="0.013 0.008" pos="0 0 0.008" mass="0.02" rgba="0.85 0.85 0.85 1"/>'
            f'<geom type="box" size="0.022 0.006 0.012" pos="0 0 0.03" mass="0.01" rgba="0.85 0.85 0.85 1"/>'
            f'</body>')
    return (f'<body name="{name}" mocap="true">'
            f'<geom type="box" size="0.09 0.09 0.015" pos="0 0 0.015" rgba="{_rgba(rgb)}"/>'
            f'<geom name="{name}/burner" type="cylinder" size="0.05 0.002" pos="0 0.02 0.032" '
            f'rgba="{_rgba(BURNER_OFF)}"/>{knob}</body>')


OBJECT_KINDS: dict[str, Kind] = {k.name: k for k in (
    Kind("block", _block, "red", True, footprint=0.045, radius=0.029, rest_z=0.02, bottom=0.02, grasp_z=0.0,
         yaw_period=np.pi / 2, support=Area("circle", (0.02,), z_low=0.02)),
    Kind("cylinder", _cylinder, "green", True, footprint=0.045, radius=0.02, rest_z=0.035, bottom=0.035, grasp_z=0.005,
         yaw_period=2 * np.pi),
    Kind("plate", _plate, "white", True, footprint=0.085, radius=PLATE_RADIUS, rest_z=0.006, bottom=0.006,
         support=Area("circle", (0.062,), z_low=0.006)),
    Kind("bowl", _bowl, "orange", True, footprint=0.06, radius=0.046, rest_z=0.0, bottom=0.0, grasp_z=0.03,
         yaw_period=np.pi / 4, container=Area("circle", (0.036,), z_low=0.008, z_high=0.05)),
    Kind("basket", _basket, "brown", False, footprint=0.12, radius=0.09, rest_z=0.0, bottom=0.0,
         container=Area("box", (0.082, 0.082), z_low=0.008, z_high=0.07)),
    Kind("mat", _mat, "green", False, footprint=0.08, radius=0.07, rest_z=0.0, bottom=0.0,
         support=Area("box", (0.07, 0.07), z_low=0.0)),
    Kind("cabinet", _cabinet, "grey", False, footprint=0.14, radius=0.15, rest_z=0.0, bottom=0.0,
         support=Area("box", (0.1, 0.09), z_low=0.14),
         container=Area("box", (0.087, 0.081), z_low=0.008, z_high=0.1), container_body="/drawer",
         drawer=True),
    Kind("stove", _stove, "black", False, footprint=0.12, radius=0.127, rest_z=0.0, bottom=0.0,
         support=Area("circle", (0.05,), center=(0.0, 0.02), z_low=0.034), knob=True),
)}
