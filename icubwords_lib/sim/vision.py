"""The left eye: camera geometry, object silhouette, roundness and fixation.

The eye is a pinhole camera rigidly attached to the head link (the 3.2.0 iCub
models carry no eye links): :data:`EYE_OFFSET` places it at the left eye, and it
looks along the head's forward axis. Each sensorimotor cycle one frame is
rendered with pybullet's TinyRenderer; the segmentation mask gives the object's
pixels directly (the robot's own body is not drawn in the eye image).

Roundness is the circularity ``4 pi A / P**2`` of the object's silhouette, with
``A`` the pixel count and ``P`` the length of the silhouette's contour traced by
marching squares at half-pixel level (``skimage.measure.find_contours``). On
pixel masks this contour length gives about 0.86 for a disc of radius 15 px and
0.75 for a 12:7 rectangle (a pixel-edge count would give about 0.62 for any
disc): the measure behind the paper's 0.87 / 0.71 / 0.43.

Fixation is a proportional visual servo: the angular offset of the fixated point
from its aim point in the image is added (times :data:`FIXATION_GAIN`) to the
current neck pan and tilt to give the neck's targets for the next cycle. Two
fixated points (:data:`FIXATION_MODES`, chosen by ``WorldSettings.fixation``):

- ``"centroid"``: the silhouette's centroid, aimed at the image centre. The neck
  tilt then encodes the object's height (the eye is only about 12 cm above the
  desk), so a network can name the three training objects from the tilt at t = 0.
- ``"base"``: the silhouette's centroid column and its lowest row (where the object
  stands on the desk), aimed at :data:`BASE_ROW`, below the centre so that tall
  objects stay in view. The tilt then encodes where the object stands, not how
  tall it is.
- ``"desk"``: the point of the desk under the object's centre (where it stands: the
  paper's "position of the object in the visual field"), held
  :data:`DESK_BELOW_DEG` below the optical axis. That point is hidden under the
  object, so it cannot be read off the image: the routine takes the object's
  position from the simulator (an idealised localiser). Pan and tilt then encode
  only where the object is, the same for every object standing on the same spot.

The camera's field of view and image size are settings of the world
(``WorldSettings.eye_fov_deg``, ``eye_width``, ``eye_height``). The defaults below
(:data:`FOV_DEG`, :data:`IMAGE_WIDTH` x :data:`IMAGE_HEIGHT`: 70 degrees, 128 x 96) keep
every object and probe whole in the image before contact; the narrow eye (40 degrees,
64 x 48: :data:`icubwords_lib.sim.world.NARROW_EYE`) cuts the 25 cm cylinder at the top and the
bottom (``docs/sweep.md``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from skimage.measure import find_contours

from icubwords_lib.base.errors import InputError

#: Eye image size (pixels) and vertical field of view (degrees).
IMAGE_WIDTH = 128
IMAGE_HEIGHT = 96
FOV_DEG = 70.0
NEAR, FAR = 0.02, 3.0

#: Left eye position in the head link frame (m): head frame x = robot's left,
#: y = up, z = forward (measured from the model at zero neck angles).
EYE_OFFSET = np.array([0.034, 0.07, 0.06])
HEAD_FORWARD = np.array([0.0, 0.0, 1.0])
HEAD_UP = np.array([0.0, 1.0, 0.0])

#: How the eye's measuring frame is made (``WorldSettings.eye_renderer``): pybullet's TinyRenderer
#: draws it (the default, about 2.3 ms a frame), or :mod:`icubwords_lib.sim.silhouette` computes
#: the object's silhouette from its pose and shape without drawing (pictures are always drawn).
EYE_RENDERERS: tuple[str, ...] = ("tinyrenderer", "analytic")

#: Fraction of the measured angular error corrected per cycle by the neck.
FIXATION_GAIN = 0.9
#: The fixated points the vision routine can use (see the module docstring).
FIXATION_MODES: tuple[str, ...] = ("centroid", "base", "desk")
#: Image row, in an image :data:`BASE_ROW_HEIGHT` rows high (pixels from the top), at which ``"base"``
#: fixation holds the silhouette's lowest row; in an image of another height, the same fraction of it
#: (at 48 rows and 40 degrees: 16.5 rows, 14 degrees, below the centre).
BASE_ROW = 40.0
BASE_ROW_HEIGHT = 48
#: Angle (degrees) below the optical axis at which ``"desk"`` fixation holds the desk point under
#: the object: the eye is about 12 cm above the desk and 30 cm from the object, so the desk
#: point is about 22 degrees below the eye's horizon and the top of the 25 cm cylinder about
#: 23 degrees above it; holding the desk point 22 degrees below the axis centres that span.
DESK_BELOW_DEG = 22.0


@dataclass(frozen=True)
class EyeFrame:
    """One eye image: RGB (H, W, 3) uint8, the object's mask (H, W) bool, and its measures."""

    rgb: np.ndarray
    mask: np.ndarray
    centroid_px: tuple[float, float] | None
    roundness: float
    #: (column, row) of the silhouette's lowest row, at the centroid's column; None when empty.
    base_px: tuple[float, float] | None = None

    @property
    def whole(self) -> bool:
        """True when the object is in view and its silhouette touches no image border (not cut)."""
        return whole_in_view(self.mask)


def focal_px(height: int = IMAGE_HEIGHT, fov_deg: float = FOV_DEG) -> float:
    """Focal length in pixels for a vertical field of view of ``fov_deg`` over ``height`` rows."""
    return 0.5 * height / np.tan(np.radians(fov_deg) / 2)


def check_mask(mask: object, name: str = "mask") -> np.ndarray:
    """Return ``mask`` as a boolean (H, W) array if it is a 2-d array of booleans (or of 0 and 1);
    else InputError (``None`` or a 0-d array is not an empty mask)."""
    try:
        a = np.asarray(mask)
    except (TypeError, ValueError):
        a = np.asarray(None)
    if a.ndim != 2 or a.dtype.kind not in "biuf" or (a.dtype.kind != "b" and not np.isin(a, (0, 1)).all()):
        what = f"array of shape {a.shape} ({a.dtype})" if a.dtype != object else type(mask).__name__
        raise InputError(f"{name} must be a 2-d array of booleans (an image's silhouette), not {what}")
    return a.astype(bool, copy=False)


def roundness(mask: np.ndarray) -> float:
    """Circularity 4 pi A / P^2 of the largest silhouette in a boolean mask (0 if empty).

    ``A`` is the number of object pixels and ``P`` the marching-squares contour
    length (pixels) of the mask padded by one empty pixel. Result in [0, ~1.1];
    clipped to [0, 1].

    The contour is traced on the object's bounding box (:func:`silhouette_box`) padded by one
    empty pixel, not on the whole image: the empty rest gives no contour segment, the segments
    come in the same order, and on a 0/1 image every contour point lies on a half pixel, so
    its coordinates (and the lengths summed) are the same numbers shifted by whole pixels: the
    result is bit-identical to tracing the whole image, at a fraction of the cost.
    """
    mask = check_mask(mask)
    area = int(mask.sum())
    if area < 3:
        return 0.0
    r0, r1, c0, c1 = silhouette_box(mask)
    contours = find_contours(np.pad(mask[r0:r1, c0:c1], 1).astype(np.float32), 0.5)
    perimeter = sum(float(np.linalg.norm(np.diff(c, axis=0), axis=1).sum()) for c in contours)
    if perimeter <= 0:
        return 0.0
    return float(min(1.0, 4.0 * np.pi * area / perimeter**2))


def silhouette_box(mask: np.ndarray) -> tuple[int, int, int, int] | None:
    """(first row, end row, first column, end column) of the object pixels of boolean ``mask`` (H, W).

    The smallest ``mask[r0:r1, c0:c1]`` holding every True pixel; None when there is none.
    """
    rows = np.flatnonzero(check_mask(mask).any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(mask.any(axis=0))
    return int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1


@dataclass(frozen=True)
class SilhouetteMeasures:
    """What the eye measures on one silhouette: as :func:`centroid`, :func:`roundness`,
    :func:`base_point` and :func:`whole_in_view` give them for the same mask."""

    centroid_px: tuple[float, float] | None
    roundness: float
    base_px: tuple[float, float] | None
    whole: bool


#: How many distinct silhouettes :func:`measure` remembers (about 1 to 12 kB each at 128 x 96).
MEASURE_CACHE_SIZE = 256


def measure(mask: np.ndarray) -> SilhouetteMeasures:
    """Centroid, roundness, base point and wholeness of boolean ``mask`` (H, W), computed together.

    Bit-identical to the four functions called on the whole mask, for less: the object's
    pixels are located once, and only inside their bounding box (:func:`silhouette_box`). A
    silhouette seen before (the same pixels at the same place in an image of the same size,
    as in the cycles where neither the object nor the neck moves) is not measured again: the
    last :data:`MEASURE_CACHE_SIZE` are remembered.
    """
    mask = check_mask(mask)
    box = silhouette_box(mask)
    if box is None:
        return SilhouetteMeasures(None, 0.0, None, False)
    r0, r1, c0, c1 = box
    crop = np.ascontiguousarray(mask[r0:r1, c0:c1])
    return _measure_crop(mask.shape, box, crop.tobytes())


@functools.lru_cache(maxsize=MEASURE_CACHE_SIZE)
def _measure_crop(
    shape: tuple[int, int], box: tuple[int, int, int, int], pixels: bytes
) -> SilhouetteMeasures:
    """:func:`measure` of the mask of ``shape`` whose ``box`` (:func:`silhouette_box`) holds ``pixels``
    (the bounding box's booleans, C order): the same index arrays as :func:`centroid` and
    :func:`base_point` find on the whole mask, so the same means."""
    r0, r1, c0, c1 = box
    crop = np.frombuffer(pixels, dtype=bool).reshape(r1 - r0, c1 - c0)
    rows, cols = np.nonzero(crop)
    rows += r0
    cols += c0
    column = float(cols.mean())
    height, width = shape
    return SilhouetteMeasures(
        centroid_px=(column, float(rows.mean())),
        roundness=roundness(crop),
        base_px=(column, float(rows.max())),
        whole=r0 > 0 and c0 > 0 and r1 < height and c1 < width,
    )


def whole_in_view(mask: np.ndarray) -> bool:
    """True when the boolean (H, W) mask has object pixels and none on the image's border."""
    mask = check_mask(mask)
    if not mask.any():
        return False
    return not (mask[0].any() or mask[-1].any() or mask[:, 0].any() or mask[:, -1].any())


def centroid(mask: np.ndarray) -> tuple[float, float] | None:
    """(column, row) centroid of the mask in pixels, or None when it is empty."""
    rows, cols = np.nonzero(check_mask(mask))
    if rows.size == 0:
        return None
    return float(cols.mean()), float(rows.mean())


def base_point(mask: np.ndarray) -> tuple[float, float] | None:
    """(centroid column, lowest row) of the mask in pixels, or None when it is empty."""
    rows, cols = np.nonzero(check_mask(mask))
    if rows.size == 0:
        return None
    return float(cols.mean()), float(rows.max())


def check_camera(fov_deg: float, width: int, height: int) -> None:
    """Raise InputError unless the eye camera is a field of view in (0, 120) degrees and a size of
    16 to 1024 pixels each way (whole numbers)."""
    try:
        ok = 0.0 < float(fov_deg) < 120.0
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise InputError(f"eye field of view {fov_deg!r} is not allowed; give degrees in (0, 120)")
    for name, n in (("width", width), ("height", height)):
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or not 16 <= n <= 1024:
            raise InputError(
                f"eye image {name} {n!r} is not allowed; give a whole number of pixels, 16 to 1024"
            )


def check_eye_renderer(renderer: str) -> str:
    """Return ``renderer`` if it is one of :data:`EYE_RENDERERS`, else raise InputError."""
    if not isinstance(renderer, str) or renderer not in EYE_RENDERERS:
        raise InputError(f"eye renderer {renderer!r} is not allowed; allowed: {', '.join(EYE_RENDERERS)}")
    return renderer


#: Sides of a rendered picture (``frame_size``, ``viewer_image``, ``eye_picture``): 16 to 2,048 pixels.
#: TinyRenderer draws on the CPU: 2,048 x 2,048 takes about 2 s a picture (measured; the figures use
#: 320 x 240). pybullet ends the whole Python process (std::bad_alloc) for a size it cannot allocate,
#: or a negative one, and a side of 0 divides by zero.
MIN_PICTURE_SIDE, MAX_PICTURE_SIDE = 16, 2048


def check_picture_size(width: object, height: object, name: str = "picture size") -> tuple[int, int]:
    """Return (width, height) if both are whole numbers of pixels in [:data:`MIN_PICTURE_SIDE`,
    :data:`MAX_PICTURE_SIDE`], else InputError naming ``name``."""
    for n in (width, height):
        if (
            isinstance(n, bool)
            or not isinstance(n, int | np.integer)
            or not (MIN_PICTURE_SIDE <= n <= MAX_PICTURE_SIDE)
        ):
            raise InputError(
                f"{name} {(width, height)!r} is not allowed; give (width, height), whole numbers of pixels "
                f"from {MIN_PICTURE_SIDE} to {MAX_PICTURE_SIDE:,} (a 2,048 x 2,048 picture takes about 2 s)"
            )
    return int(width), int(height)


def check_frame_size(size: object) -> tuple[int, int]:
    """Return a ``frame_size`` (width, height) checked by :func:`check_picture_size`."""
    if isinstance(size, (str, bytes)) or not hasattr(size, "__len__") or len(size) != 2:
        raise InputError(
            f"frame_size {size!r} is not allowed; give (width, height) in pixels, e.g. (320, 240)"
        )
    return check_picture_size(size[0], size[1], "frame_size")


def check_fixation(mode: str) -> str:
    """Return ``mode`` if it is one of :data:`FIXATION_MODES`, else raise InputError."""
    if mode not in FIXATION_MODES:
        raise InputError(f"fixation {mode!r} is not allowed; allowed: {', '.join(FIXATION_MODES)}")
    return mode


def aim_px(
    mode: str, width: int = IMAGE_WIDTH, height: int = IMAGE_HEIGHT, fov_deg: float = FOV_DEG
) -> tuple[float, float]:
    """(column, row) at which fixation ``mode`` holds its fixated point (pixels)."""
    mode = check_fixation(mode)
    if mode == "base":
        row = BASE_ROW * height / BASE_ROW_HEIGHT
    elif mode == "desk":
        row = (height - 1) / 2 + focal_px(height, fov_deg) * float(np.tan(np.radians(DESK_BELOW_DEG)))
    else:
        row = (height - 1) / 2
    return (width - 1) / 2, row


def angular_error(
    point_px: tuple[float, float],
    width: int = IMAGE_WIDTH,
    height: int = IMAGE_HEIGHT,
    aim: tuple[float, float] | None = None,
    fov_deg: float = FOV_DEG,
) -> tuple[float, float]:
    """Angles (rad) by which the eye must turn left (pan) and up (tilt) to bring ``point_px`` to ``aim``.

    ``aim`` is a (column, row) pixel position; None means the image centre.
    """
    f = focal_px(height, fov_deg)
    cx, cy = point_px
    mx, my = (width - 1) / 2, (height - 1) / 2
    ax, ay = aim if aim is not None else (mx, my)
    # Angle of a pixel from the optical axis: arctan(offset / f); the error is the difference of two.
    pan = np.arctan2(mx - cx, f) - np.arctan2(mx - ax, f)  # point left of the aim -> turn left (+)
    tilt = np.arctan2(my - cy, f) - np.arctan2(my - ay, f)  # point above the aim -> look up (+)
    return float(pan), float(tilt)


def servo_step(pan: float, tilt: float, d_pan: float, d_tilt: float) -> tuple[float, float]:
    """One step of the proportional visual servo: neck targets (rad) that correct
    :data:`FIXATION_GAIN` of the angular error (``d_pan``, ``d_tilt`` rad, e.g. from
    :func:`angular_error`) from the current neck angles ``pan``, ``tilt`` (rad); not clipped."""
    return pan + FIXATION_GAIN * d_pan, tilt + FIXATION_GAIN * d_tilt


def angles_to(
    eye: np.ndarray, forward: np.ndarray, up: np.ndarray, target: np.ndarray, below: float = 0.0
) -> tuple[float, float]:
    """Angles (rad) by which an eye at ``eye`` looking along ``forward`` (``up``: its up vector; world
    frame, m) must turn left (pan) and up (tilt) to see world point ``target`` ``below`` rad under its
    optical axis."""
    left = np.cross(up, forward)
    d = np.asarray(target, dtype=float) - eye
    pan = np.arctan2(float(d @ left), float(d @ forward))
    tilt = np.arctan2(float(d @ up), float(np.hypot(d @ forward, d @ left))) + below
    return float(pan), float(tilt)
