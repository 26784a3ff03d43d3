"""The analytic eye: the object's silhouette in the eye image, computed without a renderer.

The eye sees one known primitive (sphere, box or cylinder) alone: the robot and the desk are
not drawn in the measuring frame (:mod:`icubwords_lib.sim.world`). Its silhouette is then the
projection of a convex polyhedron, which is the convex hull of the projected vertices, and
filling that polygon gives the object's pixels without rendering the image.

To give TinyRenderer's pixels, the polyhedron is the one TinyRenderer draws, not the ideal
shape: pybullet tessellates a primitive visual shape by sampling its support points (with a
collision margin of 1 mm) in the 42 directions of a once-subdivided icosahedron (Bullet's
``btShapeHull``), so its sphere is a 42-vertex polyhedron (the silhouette of a 12 cm sphere is
about 5 % smaller than a disc) and its cylinder the hull of those support points of a 32-sided
prism. :func:`visual_vertices` builds the same points.

Pixel convention (TinyRenderer's): the frustum's x from -1 to 1 spans ``width`` pixels, and
pixel column ``c`` is sampled at ``c`` (not ``c + 0.5``), so its centre is at
``-1 + 2 c / width``; rows likewise, counted from the bottom, then flipped so that row 0 is the
top of the image. A pixel whose sample point lies on the polygon's edge belongs to the object.

Measured on the scripted reach of the six preset objects (``tests/test_eye_silhouette.py``):
the masks are identical to TinyRenderer's on 178 of the 180 frames, and differ by one pixel on
the other two (see that test's docstring).
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy.spatial import ConvexHull, QhullError
from skimage.draw import polygon as fill_polygon

from icubwords_lib.sim.objects import ObjectSpec

#: The collision margin (m) pybullet gives a primitive visual shape before tessellating it.
VISUAL_MARGIN = 0.001
#: Sides of the prism pybullet makes of a cylinder visual shape before tessellating it.
CYLINDER_SIDES = 32


def _icosphere_directions() -> np.ndarray:
    """The 42 unit directions (shape (42, 3)) Bullet's ``btShapeHull`` samples support points in.

    The 12 vertices of an icosahedron with two vertices on the z axis (one ring of five at
    z = -1/sqrt(5) starting at azimuth -36 degrees, one at z = +1/sqrt(5) starting at -72
    degrees) and the 30 midpoints of its edges pushed out onto the unit sphere.
    """
    z, rho = 1 / math.sqrt(5), 2 / math.sqrt(5)
    lower = [(rho * math.cos(a), rho * math.sin(a), -z) for a in np.radians(-36.0 - 72.0 * np.arange(5))]
    upper = [(rho * math.cos(a), rho * math.sin(a), z) for a in np.radians(-72.0 - 72.0 * np.arange(5))]
    vertices = np.array([(0.0, 0.0, -1.0), *lower, *upper, (0.0, 0.0, 1.0)])
    dist = np.linalg.norm(vertices[:, None] - vertices[None], axis=2)
    edge = dist[dist > 1e-9].min()
    i, j = np.nonzero(np.triu(np.abs(dist - edge) < 1e-9))
    mids = vertices[i] + vertices[j]
    return np.vstack([vertices, mids / np.linalg.norm(mids, axis=1, keepdims=True)])


#: The sample directions of :func:`_icosphere_directions`.
HULL_DIRECTIONS: np.ndarray = _icosphere_directions()


@functools.lru_cache(maxsize=64)
def visual_vertices(spec: ObjectSpec) -> np.ndarray:
    """Vertices (m, shape (N, 3), the object's own frame) of the polyhedron TinyRenderer draws for ``spec``.

    Box: its 8 corners. Sphere: the radius times each of :data:`HULL_DIRECTIONS`. Cylinder (axis
    along local z): in each direction, the vertex of the 32-sided prism farthest along it (the
    first of a tie, top rim before bottom rim, as Bullet's search) plus :data:`VISUAL_MARGIN`
    along the direction. The array is read-only (it is cached).
    """
    if spec.shape == "box":
        half = np.asarray(spec.size, dtype=float) / 2
        signs = np.array([(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
        out = signs * half
    elif spec.shape == "sphere":
        out = HULL_DIRECTIONS * (spec.size[0] / 2)
    else:
        radius, length = spec.size[0] / 2, spec.size[1]
        angle = 2 * np.pi * np.arange(CYLINDER_SIDES) / CYLINDER_SIDES
        ring = np.stack([radius * np.sin(angle), radius * np.cos(angle)], axis=1)
        prism = np.empty((2 * CYLINDER_SIDES, 3))
        prism[0::2, :2] = ring
        prism[0::2, 2] = length / 2
        prism[1::2, :2] = ring
        prism[1::2, 2] = -length / 2
        farthest = np.argmax(HULL_DIRECTIONS @ prism.T, axis=1)  # argmax keeps the first of a tie
        out = prism[farthest] + VISUAL_MARGIN * HULL_DIRECTIONS
    out.setflags(write=False)
    return out


def clip_from_world(view: tuple[float, ...], projection: tuple[float, ...]) -> np.ndarray:
    """The (4, 4) matrix taking homogeneous world points (m) to clip coordinates.

    ``view`` and ``projection``: pybullet's 16-number column-major matrices
    (``computeViewMatrix``, ``computeProjectionMatrixFOV``).
    """
    v = np.asarray(view, dtype=float).reshape(4, 4).T
    pr = np.asarray(projection, dtype=float).reshape(4, 4).T
    return pr @ v


def image_points(
    points: np.ndarray, clip: np.ndarray, width: int, height: int, near: float
) -> np.ndarray | None:
    """Image positions (column, row; pixels, row 0 at the top), shape (N, 2), of world points (N, 3).

    ``clip`` from :func:`clip_from_world`. None when a point is nearer the eye than ``near`` (m),
    or behind it: its projection would need clipping, which this eye does not do.
    """
    homogeneous = np.empty((len(points), 4))
    homogeneous[:, :3] = points
    homogeneous[:, 3] = 1.0
    h = homogeneous @ clip.T
    if np.any(h[:, 3] < near):
        return None
    ndc = h[:, :2] / h[:, 3:4]
    cols = (ndc[:, 0] + 1.0) * (width / 2)
    rows = (height - 1) - (ndc[:, 1] + 1.0) * (height / 2)
    return np.stack([cols, rows], axis=1)


def convex_mask(points: np.ndarray, width: int, height: int) -> np.ndarray:
    """Boolean (height, width) mask of the pixels inside the convex hull of image ``points`` (N, 2).

    The hull is scipy's (Qhull); the fill is scikit-image's ``draw.polygon``, which takes a pixel
    whose centre lies inside the polygon. Empty when the points span no area.
    """
    mask = np.zeros((height, width), dtype=bool)
    try:
        corners = points[ConvexHull(points).vertices]
    except QhullError:  # all points on a line (or fewer than three): no area, no pixels
        return mask
    rows, cols = fill_polygon(corners[:, 1], corners[:, 0], shape=(height, width))
    mask[rows, cols] = True
    return mask


def object_mask(
    spec: ObjectSpec,
    position: tuple[float, float, float],
    quaternion: tuple[float, float, float, float],
    clip: np.ndarray,
    width: int,
    height: int,
    near: float,
) -> np.ndarray | None:
    """The object's silhouette, boolean (height, width), for its pose in the world.

    ``position`` (m) and ``quaternion`` (x, y, z, w) of the object's frame, as pybullet's
    ``getBasePositionAndOrientation`` gives them; ``clip`` from :func:`clip_from_world`. None
    when part of the object is nearer the eye than ``near`` (see :func:`image_points`).
    """
    x, y, z, w = quaternion
    rot = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    world = visual_vertices(spec) @ rot.T + np.asarray(position, dtype=float)
    pts = image_points(world, clip, width, height, near)
    return None if pts is None else convex_mask(pts, width, height)
