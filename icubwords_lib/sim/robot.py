"""The iCub: robotology's official model, reduced to what the experiment uses.

The model is ``iCubGazeboV2_5`` from the ``icub-models`` package (212 joints,
213 links). Loading it as shipped into pybullet fails (joint queries break from
128 joints on), weighs 200 kg (174 links carry no ``<inertial>`` and pybullet
gives each 1 kg), and its arm and neck carry placeholder limits
(``effort="50000" velocity="50000"``). :func:`reduced_urdf` therefore writes a
copy of the official URDF in which

* every link without an inertial gets a tiny one (1 g), so the robot weighs what
  its real links weigh (about 33 kg; the paper quotes 23 kg for its iCub);
* every joint the experiment does not move becomes ``fixed``, with the posture
  angle of :data:`POSTURE` baked into its origin, so that
  ``URDF_MERGE_FIXED_LINKS`` leaves only the moving joints: the right shoulder
  roll (the one actuated joint), neck pitch (tilt), neck yaw (pan) and the right
  wrist yaw, which is held still and only keeps the hand a link of its own so
  that the touch sensor can tell the hand from the forearm;
* only the right wrist and hand keep their collision meshes, which makes loading
  fast. The forearm and elbow meshes were dropped after a measurement:
  with the arm at shoulder height their hull hangs about 5 cm below the hand
  (closest-point queries against the desk), so with the hand 2 cm above the desk
  top the elbow met the desk's near edge, jammed, and the contact solver blew the
  arm and the object apart (contact forces above 1e5 N). The objects stand where
  only the hand reaches them;
* mesh paths are absolute, so the copy can live in a cache folder.

The posture: the right arm is lifted forward to shoulder height (shoulder pitch
-90 degrees) with the elbow almost straight; shoulder roll then swings the
whole arm in a horizontal plane from the side of the body (roll 1.4 rad) to the
front (roll 0), the paper's "move the right arm from the side of the robot to
the front". The arm never meets the body on that sweep.
"""

from __future__ import annotations

import functools
import hashlib
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from icubwords_lib import __version__
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import atomic_path, remove_stale_temporaries

#: The official model used (robotology icub-models).
MODEL_NAME = "iCubGazeboV2_5"

#: Joints that stay movable after the reduction, in pybullet joint order of use.
SHOULDER_JOINT = "r_shoulder_roll"
NECK_TILT_JOINT = "neck_pitch"
NECK_PAN_JOINT = "neck_yaw"
WRIST_JOINT = "r_wrist_yaw"
MOVABLE_JOINTS: tuple[str, ...] = (SHOULDER_JOINT, NECK_TILT_JOINT, NECK_PAN_JOINT, WRIST_JOINT)

#: Angles (rad) baked into the joints that are made fixed; every other joint is at 0.
POSTURE: dict[str, float] = {
    "r_shoulder_pitch": -1.5708,
    "r_shoulder_yaw": 0.0,
    "r_elbow": 0.30,
    "r_wrist_prosup": 0.0,
    "r_wrist_pitch": 0.0,
    "l_shoulder_roll": 0.35,
    "l_elbow": 0.6,
}

#: Links that keep their collision meshes: the right wrist and hand (see the module docstring).
COLLIDING_LINKS = frozenset({"r_wrist_1", "r_hand"})

#: The hand link (the touch sensor's link).
HAND_LINK = "r_hand"

#: Mass and inertia given to links that have no <inertial> in the official model.
TINY_MASS_KG = 1e-3
TINY_INERTIA = 1e-7


def source_urdf() -> Path:
    """Path of the official iCub URDF installed by ``icub-models``."""
    import icub_models  # only when the URDF is built, not on every import

    return Path(icub_models.get_model_file(MODEL_NAME))


def _share_dir(urdf: Path) -> Path:
    """The folder that ``package://`` mesh paths are relative to (``<prefix>/share``)."""
    # <prefix>/share/iCub/robots/<model>/model.urdf -> <prefix>/share
    return urdf.parents[3]


def _bake(origin: ET.Element | None, axis: ET.Element | None, angle: float, joint: ET.Element) -> None:
    """Rewrite ``joint``'s origin so that it includes a rotation of ``angle`` about its axis."""
    if origin is None:
        origin = ET.SubElement(joint, "origin", xyz="0 0 0", rpy="0 0 0")
    rpy = [float(v) for v in origin.get("rpy", "0 0 0").split()]
    ax = np.array([float(v) for v in axis.get("xyz").split()]) if axis is not None else np.array([1.0, 0, 0])
    rot = Rotation.from_euler("xyz", rpy) * Rotation.from_rotvec(ax / np.linalg.norm(ax) * angle)
    origin.set("rpy", " ".join(f"{v:.12g}" for v in rot.as_euler("xyz")))


def reduced_urdf_text(src: Path | None = None, visuals: bool = False) -> str:
    """Return the text of the reduced iCub URDF (see the module docstring).

    With ``visuals=False`` (the default, used for every trial) the visual meshes
    are dropped: loading is then many times faster (``benchmarks/bench_world.py``), and the
    robot is invisible to the eye camera anyway. ``visuals=True`` keeps them for
    pictures of the scene.
    """
    src = source_urdf() if src is None else src
    share = _share_dir(src)
    root = ET.parse(src).getroot()
    for link in root.findall("link"):
        if link.find("inertial") is None:
            inertial = ET.SubElement(link, "inertial")
            ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
            ET.SubElement(inertial, "mass", value=f"{TINY_MASS_KG:g}")
            i = f"{TINY_INERTIA:g}"
            ET.SubElement(inertial, "inertia", ixx=i, iyy=i, izz=i, ixy="0", ixz="0", iyz="0")
        if not visuals:
            for visual in link.findall("visual"):
                link.remove(visual)
        if link.get("name") not in COLLIDING_LINKS:
            for collision in link.findall("collision"):
                link.remove(collision)
    for joint in root.findall("joint"):
        name = joint.get("name")
        if joint.get("type") == "fixed" or name in MOVABLE_JOINTS:
            continue
        angle = POSTURE.get(name, 0.0)
        if angle:
            _bake(joint.find("origin"), joint.find("axis"), angle, joint)
        joint.set("type", "fixed")
    for mesh in root.iter("mesh"):
        fn = mesh.get("filename", "")
        if fn.startswith("package://"):
            mesh.set("filename", str(share / fn[len("package://") :]))
    # Explicit, realistic limits for the joints that move (the model's are placeholders).
    for joint in root.findall("joint"):
        if joint.get("name") in MOVABLE_JOINTS:
            limit = joint.find("limit")
            limit.set("effort", "20")
            limit.set("velocity", "2")
    return ET.tostring(root, encoding="unicode")


def cache_dir() -> Path:
    """Folder for generated files (``$ICUBWORDS_CACHE`` if set and not empty, else ``~/.cache/icubwords``)."""
    return Path(os.environ.get("ICUBWORDS_CACHE") or Path.home() / ".cache" / "icubwords")


def urdf_total_mass(text: str) -> float:
    """Sum of the link masses (kg) declared in a URDF text."""
    root = ET.fromstring(text)
    return float(sum(float(m.get("value")) for m in root.iter("mass")))


@dataclass(frozen=True)
class ReducedModel:
    """A reduced URDF on disk and what it was made from."""

    path: Path
    source: Path


@functools.lru_cache(maxsize=1)
def reduced_urdf(visuals: bool = False) -> ReducedModel:
    """Write (once, cached by content) and return the reduced iCub URDF."""
    src = source_urdf()
    text = reduced_urdf_text(src, visuals=visuals)
    digest = hashlib.sha256((text + __version__).encode()).hexdigest()[:16]
    folder = cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(
            f"URDF cache folder {str(folder)!r} cannot be created ({exc.strerror}); "
            "point ICUBWORDS_CACHE at a writable folder"
        ) from None
    path = folder / f"icub_reduced_{digest}.urdf"
    try:  # a cached copy is trusted only if it is exactly the text (a damaged one is rewritten)
        cached_ok = path.read_text() == text
    except (OSError, UnicodeDecodeError):
        cached_ok = False
    if not cached_ok:
        remove_stale_temporaries(folder)
        try:
            with atomic_path(path) as tmp:
                tmp.write_text(text)
        except InputError as exc:
            raise InputError(f"{exc}; point ICUBWORDS_CACHE at a writable folder") from None
    return ReducedModel(path=path, source=src)
