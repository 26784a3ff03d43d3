"""The eye's measures on the silhouette's bounding box are bit-identical to those on the whole image."""

from __future__ import annotations

import numpy as np
import pytest
from skimage.measure import find_contours

from icubwords_lib.base.errors import InputError
from icubwords_lib.sim import vision


def whole_image_roundness(mask: np.ndarray) -> float:
    """Roundness as it was computed before the bounding box: contours of the whole padded image."""
    area = int(mask.sum())
    if area < 3:
        return 0.0
    contours = find_contours(np.pad(mask, 1).astype(np.float32), 0.5)
    perimeter = sum(float(np.linalg.norm(np.diff(c, axis=0), axis=1).sum()) for c in contours)
    if perimeter <= 0:
        return 0.0
    return float(min(1.0, 4.0 * np.pi * area / perimeter**2))


def masks() -> list[np.ndarray]:
    """Convex silhouettes, blobs of several parts, masks touching each border, a pixel, empty."""
    rng = np.random.default_rng(21)
    yy, xx = np.mgrid[:96, :128]
    out = [np.zeros((96, 128), bool), np.ones((96, 128), bool)]
    for _ in range(40):
        cx, cy = rng.uniform(-10, 138), rng.uniform(-10, 106)
        a, b, t = rng.uniform(0.5, 40), rng.uniform(0.5, 25), rng.uniform(0, np.pi)
        u = (xx - cx) * np.cos(t) + (yy - cy) * np.sin(t)
        v = -(xx - cx) * np.sin(t) + (yy - cy) * np.cos(t)
        out.append((u / a) ** 2 + (v / b) ** 2 <= 1)
    for p in (0.02, 0.3, 0.7):
        out.append(rng.random((96, 128)) < p)
    pixel = np.zeros((48, 64), bool)
    pixel[47, 0] = True
    out.append(pixel)
    return out


def test_silhouette_box_holds_every_pixel_and_no_more():
    for mask in masks():
        box = vision.silhouette_box(mask)
        if not mask.any():
            assert box is None
            continue
        r0, r1, c0, c1 = box
        assert mask[r0:r1, c0:c1].sum() == mask.sum()
        assert mask[r0].any() and mask[r1 - 1].any() and mask[:, c0].any() and mask[:, c1 - 1].any()


def test_roundness_is_bit_identical_to_the_whole_image_contour():
    for k, mask in enumerate(masks()):
        assert vision.roundness(mask) == whole_image_roundness(mask), k


def test_measure_is_bit_identical_to_the_four_measures_and_remembers_a_silhouette():
    for k, mask in enumerate(masks()):
        first, again = vision.measure(mask), vision.measure(mask.copy())
        for m in (first, again):
            assert m.centroid_px == vision.centroid(mask), k
            assert m.base_px == vision.base_point(mask), k
            assert m.roundness == whole_image_roundness(mask), k
            assert m.whole == vision.whole_in_view(mask), k
        if mask.any():
            assert again is first  # measured once


def test_the_same_pixels_elsewhere_or_in_another_image_are_measured_afresh():
    mask = np.zeros((20, 30), bool)
    mask[5:9, 6:12] = True
    moved = np.roll(mask, 3, axis=1)
    bigger = np.zeros((21, 30), bool)
    bigger[:20] = mask
    m, m_moved, m_bigger = vision.measure(mask), vision.measure(moved), vision.measure(bigger)
    assert m_moved.centroid_px == (m.centroid_px[0] + 3, m.centroid_px[1])
    assert m_moved.roundness == m.roundness
    assert m_bigger == m and m_bigger is not m
    edge = np.zeros((20, 30), bool)
    edge[5:9, 24:30] = True  # the same pixels at the right border: not whole
    assert vision.measure(mask).whole and not vision.measure(edge).whole


def test_measure_refuses_what_is_not_a_mask():
    with pytest.raises(InputError, match="mask must be a 2-d array of booleans"):
        vision.measure(np.ones(5, bool))
