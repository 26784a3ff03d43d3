"""The objects on the desk: the paper's three training objects and the three probes.

Sizes are the paper's: sphere of diameter 12 cm, box 12 x 7 x 7 cm, cylinder of
diameter 4 cm and height 25 cm. Every object can be scaled, turned about the
vertical, laid down (cylinders) and fixed to the desk, so the probes of the
paper's Figure 8 are the same code with other settings:

* ``rolling-cylinder``: the cylinder, free, lying with its axis along the arm's
  radius (parallel to the arm at the moment of contact), so the hand's sideways
  push rolls it away;
* ``sliding-cylinder``: the same cylinder turned 90 degrees, its axis along the
  hand's path, with a desk contact that resists rolling and turning (Bullet's rolling and
  spinning friction 0.02 m, ten times the rolling probe's), so that, as the paper's Figure 8B
  says, it "tends to slide while in contact with the arm" and "can easily slide but not roll":
  in the scripted reach the hand touches it for 25 of 30 cycles and it turns at most 0.06 rad,
  at every offset of +-5 mm (``docs/sliding_probe.md``);
* ``fixed-box``: the training box, fixed to the desk;
* ``low-friction-sliding-cylinder``: the sliding probe with the rolling probe's contact
  (rolling and spinning friction 0.002; CHANGELOG.md, 0.3.0): in the scripted reach the hand touches
  it for 7 of 30 cycles (the box: 24), it turns 0.79 rad and the contact is lost. No placement or
  axis angle (80 to 100 deg, radial offset -2 to +2 cm) with that contact keeps it sliding, and a
  rolling friction of 0.0075 or more also stops the rolling probe from rolling away, so the two
  probes cannot share one.

A fixed object is a static body (mass 0): the guide measured that a fixed
constraint lets a strong arm push a standing cylinder by centimetres, while a
static body never moves.

Physical constants (masses in kg, friction coefficients dimensionless, Bullet's
rolling friction in metres of lever arm) are chosen so that the behaviours the
paper describes are real and measurable (see ``tests/test_world.py``).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass

from icubwords_lib.base.checks import check_choice, check_float, check_int
from icubwords_lib.base.errors import InputError

SHAPES = ("sphere", "box", "cylinder")
#: Size factors an object may be scaled by: it must still fit the desk and the hand.
MIN_SCALE, MAX_SCALE = 0.5, 1.5


@dataclass(frozen=True)
class ObjectSpec:
    """What an object is and how it sits on the desk.

    Attributes:
        name: identifier (one of :data:`OBJECT_NAMES` for the presets).
        shape: ``"sphere"``, ``"box"`` or ``"cylinder"``.
        size: metres; sphere ``(diameter,)``, box ``(length, width, height)`` with
            the length along the hand's path, cylinder ``(diameter, length)``.
        lying: a cylinder lies on its side (axis horizontal) instead of standing.
        axis_angle_deg: for a lying cylinder, the angle (deg) of its axis from the
            arm's direction (0: along the arm, the push rolls it) towards the hand's
            path (90: along the path, the push slides it).
        fixed: static body attached to the desk (never moves).
        mass: kg (ignored when fixed).
        lateral_friction, rolling_friction, spinning_friction, restitution: Bullet's
            contact parameters for this body (the desk and hand use their own; Bullet
            multiplies lateral frictions of the two bodies).
        rgba: colour for pictures.
        word: index 0, 1, 2 of the word the object is trained with, or None for probes.
    """

    name: str
    shape: str
    size: tuple[float, ...]
    lying: bool = False
    axis_angle_deg: float = 0.0
    fixed: bool = False
    mass: float = 0.1
    lateral_friction: float = 0.5
    rolling_friction: float = 0.0
    spinning_friction: float = 0.0
    restitution: float = 0.0
    rgba: tuple[float, float, float, float] = (0.8, 0.2, 0.2, 1.0)
    word: int | None = None

    def __post_init__(self) -> None:
        check_choice(self.shape, f"object {self.name!r}: shape", SHAPES)
        n_sizes = {"sphere": 1, "box": 3, "cylinder": 2}[self.shape]
        if not isinstance(self.size, tuple) or len(self.size) != n_sizes:
            raise InputError(f"object {self.name!r}: size {self.size!r} must be {n_sizes} lengths (m)")
        for v in self.size:
            check_float(v, f"object {self.name!r}: size", 0, 1, lo_open=True, unit="m", why="the desk")
        check_float(self.mass, f"object {self.name!r}: mass", 0, lo_open=True, unit="kg")
        for name in ("lateral_friction", "rolling_friction", "spinning_friction"):
            check_float(getattr(self, name), f"object {self.name!r}: {name}", 0)
        check_float(self.restitution, f"object {self.name!r}: restitution", 0, 1)
        check_float(self.axis_angle_deg, f"object {self.name!r}: axis_angle_deg", -180, 180, unit="deg")
        if self.word is not None:
            check_int(self.word, f"object {self.name!r}: word", 0, 2)

    def scaled(self, scale: float) -> ObjectSpec:
        """The same object with every dimension multiplied by ``scale`` (mass by scale**3)."""
        return dataclasses.replace(
            self,
            size=tuple(s * scale for s in self.size),
            mass=self.mass * scale**3,
        )

    @property
    def height(self) -> float:
        """Height (m) of the object's top above the desk."""
        if self.shape == "sphere":
            return self.size[0]
        if self.shape == "box":
            return self.size[2]
        return self.size[0] if self.lying else self.size[1]


SPHERE = ObjectSpec(
    name="sphere",
    shape="sphere",
    size=(0.12,),
    mass=0.15,
    lateral_friction=0.8,
    rolling_friction=2e-4,
    spinning_friction=2e-4,
    rgba=(0.85, 0.15, 0.15, 1.0),
    word=0,
)
BOX = ObjectSpec(
    name="box",
    shape="box",
    size=(0.12, 0.07, 0.07),
    mass=0.3,
    lateral_friction=0.5,
    restitution=0.0,
    rgba=(0.15, 0.35, 0.85, 1.0),
    word=1,
)
CYLINDER = ObjectSpec(
    name="cylinder",
    shape="cylinder",
    size=(0.04, 0.25),
    fixed=True,
    rgba=(0.15, 0.7, 0.25, 1.0),
    word=2,
)
ROLLING_CYLINDER = dataclasses.replace(
    CYLINDER,
    name="rolling-cylinder",
    lying=True,
    fixed=False,
    mass=0.2,
    lateral_friction=0.8,
    rolling_friction=2e-3,
    spinning_friction=2e-3,
    rgba=(0.2, 0.75, 0.75, 1.0),
    word=None,
)
#: The sliding probe with the rolling probe's desk contact: it turns and loses the hand (the
#: module docstring).
LOW_FRICTION_SLIDING_CYLINDER = dataclasses.replace(
    ROLLING_CYLINDER,
    name="low-friction-sliding-cylinder",
    axis_angle_deg=90.0,
    lateral_friction=0.5,
    rgba=(0.75, 0.6, 0.15, 1.0),
)
#: The sliding probe: its desk contact resists rolling (Bullet's rolling friction 0.02 m: as large
#: as its radius, so a push rolls it only if its sideways force exceeds the normal load) and
#: turning about the vertical (spinning friction 0.02 m); measured in the module docstring.
SLIDING_CYLINDER = dataclasses.replace(
    LOW_FRICTION_SLIDING_CYLINDER,
    name="sliding-cylinder",
    rolling_friction=0.02,
    spinning_friction=0.02,
)
FIXED_BOX = dataclasses.replace(BOX, name="fixed-box", fixed=True, rgba=(0.5, 0.2, 0.7, 1.0), word=None)

PRESETS: dict[str, ObjectSpec] = {
    o.name: o
    for o in (
        SPHERE,
        BOX,
        CYLINDER,
        ROLLING_CYLINDER,
        SLIDING_CYLINDER,
        FIXED_BOX,
        LOW_FRICTION_SLIDING_CYLINDER,
    )
}
#: The names accepted by :func:`get_object` and the command line.
OBJECT_NAMES: tuple[str, ...] = tuple(PRESETS)
#: The three objects the network is trained on, in word order.
TRAINING_OBJECTS: tuple[str, ...] = ("sphere", "box", "cylinder")
#: The paper's Figure 8 probes.
PROBE_OBJECTS: tuple[str, ...] = ("rolling-cylinder", "sliding-cylinder", "fixed-box")
#: The label (1, 2, 3) the paper's Figure 8 reports for each probe: rolls, slides, is fixed.
PAPER_PROBE_LABELS: dict[str, int] = {"rolling-cylinder": 1, "sliding-cylinder": 2, "fixed-box": 3}
#: The roundness the paper gives each training object (its Figure 7 and text: sphere ~0.87, box ~0.71,
#: cylinder ~0.43), in [0, 1].
PAPER_ROUNDNESS: dict[str, float] = {"sphere": 0.87, "box": 0.71, "cylinder": 0.43}


def get_object(name: str | ObjectSpec) -> ObjectSpec:
    """Return the preset called ``name`` (an :class:`ObjectSpec` is returned unchanged)."""
    if isinstance(name, ObjectSpec):
        return name
    if not isinstance(name, str):
        raise InputError(f"object {name!r} is not an object name; allowed: {', '.join(OBJECT_NAMES)}")
    try:
        return PRESETS[name]
    except KeyError:
        raise InputError(f"unknown object {name!r}; allowed: {', '.join(OBJECT_NAMES)}") from None


def check_scale(scale: float) -> float:
    """Return ``scale`` as a float if it is a positive finite number, else raise InputError.

    A text such as ``'1'`` is not a number (nor is True)."""
    if isinstance(scale, bool) or not isinstance(scale, numbers.Real):
        raise InputError(f"scale {scale!r} is not a number; give a positive finite number")
    s = float(scale)
    if not math.isfinite(s) or s <= 0:
        raise InputError(f"scale {scale!r} is not allowed; give a positive finite number (1 = paper size)")
    if not MIN_SCALE <= s <= MAX_SCALE:
        raise InputError(
            f"scale {s:g} is not allowed; the object must fit the desk and hand: "
            f"{MIN_SCALE:g} to {MAX_SCALE:g}"
        )
    return s
