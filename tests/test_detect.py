"""T-pose detection (sec. 3.1) and blob finding on synthetic images."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from armcap.colour import ColourModel
from armcap.detect import TrackingError, detect_tpose, find_blobs, scan_regions
from armcap.errors import ArmcapError
from armcap.markers import MARKERS, REFERENCE_COLOURS, parse_colour

COLOURS = {name: parse_colour(REFERENCE_COLOURS[name]) for name in MARKERS}
# T-pose, left to right, a slightly tilted line; gloves bigger than bands.
CENTRES = [(60, 250), (170, 246), (262, 240), (378, 238), (470, 233), (580, 228)]
RADII = [19, 14, 12, 12, 14, 20]


def noisy_background(rng: np.random.Generator, w: int = 640, h: int = 480) -> np.ndarray:
    """A dull grey-brown background with pixel noise, (h, w, 3) uint8."""
    base = np.array([95, 105, 115], float)
    img = base + rng.normal(0, 8, (h, w, 3))
    return np.clip(img, 0, 255).astype(np.uint8)


def draw_tpose(rng: np.random.Generator, skip: tuple[int, ...] = ()) -> np.ndarray:
    img = noisy_background(rng)
    for m, ((x, y), r) in enumerate(zip(CENTRES, RADII)):
        if m in skip:
            continue
        rgb = COLOURS[MARKERS[m]]
        cv2.circle(img, (x, y), r, (rgb[2], rgb[1], rgb[0]), -1)
    return img


def test_detect_tpose_finds_the_six_discs_exactly() -> None:
    rng = np.random.default_rng(0)
    img = draw_tpose(rng)
    found = detect_tpose(img, ColourModel(COLOURS))
    # cv2 draws a disc centred on pixel (x, y), whose centre is (x + .5, y + .5).
    expected = np.array(CENTRES, float) + 0.5
    np.testing.assert_allclose(found, expected, atol=0.5)


def test_shared_colours_follow_the_tpose_order() -> None:
    # Put the pink and yellow-green pairs at other places: the order still decides.
    rng = np.random.default_rng(1)
    img = noisy_background(rng)
    centres = [(40, 200), (200, 180), (300, 300), (330, 120), (420, 200), (600, 200)]
    for m, (x, y) in enumerate(centres):
        b, g, r = COLOURS[MARKERS[m]][::-1]
        cv2.circle(img, (x, y), 15, (b, g, r), -1)
    found = detect_tpose(img, ColourModel(COLOURS))
    np.testing.assert_allclose(found, np.array(centres, float) + 0.5, atol=0.5)


def test_clutter_of_a_marker_colour_out_of_order_is_ignored() -> None:
    rng = np.random.default_rng(2)
    img = draw_tpose(rng)
    # A small blue patch left of everything: left_hand must stay the rightmost blue.
    b, g, r = COLOURS["left_hand"][::-1]
    cv2.circle(img, (20, 100), 8, (b, g, r), -1)
    found = detect_tpose(img, ColourModel(COLOURS))
    np.testing.assert_allclose(found, np.array(CENTRES, float) + 0.5, atol=0.5)


@pytest.mark.parametrize("missing", [0, 1, 4, 5])
def test_missing_marker_raises_naming_it(missing: int) -> None:
    rng = np.random.default_rng(3)
    img = draw_tpose(rng, skip=(missing,))
    with pytest.raises(TrackingError, match=f"camera 1: {MARKERS[missing]} not seen"):
        detect_tpose(img, ColourModel(COLOURS), camera=1)
    assert issubclass(TrackingError, ArmcapError)


def test_missing_marker_is_nan_when_not_required() -> None:
    rng = np.random.default_rng(4)
    img = draw_tpose(rng, skip=(5,))
    found = detect_tpose(img, ColourModel(COLOURS), require=False)
    assert np.all(np.isnan(found[5]))
    np.testing.assert_allclose(found[:5], np.array(CENTRES[:5], float) + 0.5, atol=0.5)


def test_wrong_order_raises() -> None:
    rng = np.random.default_rng(5)
    img = noisy_background(rng)
    # Blue (left_hand) on the far left, red (right_hand) on the far right: mirrored.
    order = [5, 1, 2, 3, 4, 0]
    for pos, m in zip(CENTRES, order):
        b, g, r = COLOURS[MARKERS[m]][::-1]
        cv2.circle(img, pos, 15, (b, g, r), -1)
    with pytest.raises(TrackingError, match="not in T-pose order"):
        detect_tpose(img, ColourModel(COLOURS))


def test_scan_regions_splits_a_column_band_by_rows() -> None:
    mask = np.zeros((100, 60), bool)
    mask[10:20, 20:30] = True
    mask[60:75, 22:34] = True  # same columns, other rows
    regions = scan_regions(mask, min_area=10)
    assert len(regions) == 2
    centres = sorted(tuple(r.centre) for r in regions)
    assert centres[0] == pytest.approx((25.0, 15.0)) or centres[1] == pytest.approx((25.0, 15.0))
    areas = sorted(r.area for r in regions)
    assert areas == [100, 180]


@pytest.mark.parametrize("step", [1, 2])
def test_find_blobs_centres_and_areas(step: int) -> None:
    rng = np.random.default_rng(6)
    img = noisy_background(rng)
    model = ColourModel(COLOURS)
    b, g, r = COLOURS["right_shoulder"][::-1]
    cv2.rectangle(img, (100, 50), (129, 69), (b, g, r), -1)  # 30 x 20 px
    cv2.circle(img, (400, 300), 10, (b, g, r), -1)
    centres, areas, reach = find_blobs(img, model, 4, step=step)
    assert centres.shape == (2, 2) and areas.shape == (2,)
    np.testing.assert_allclose(centres[0], (115.0, 60.0), atol=0.3 * step)
    np.testing.assert_allclose(centres[1], (400.5, 300.5), atol=0.3 * step)
    assert areas[0] == pytest.approx(600, rel=0.02)
    np.testing.assert_allclose(reach, (15.0, 10.5), atol=step)  # half the longer side
    # Inside an ROI only the disc remains; outside anything, nothing.
    c_roi, _, _ = find_blobs(img, model, 2, roi=(350, 250, 450, 350), step=step)
    np.testing.assert_allclose(c_roi, [(400.5, 300.5)], atol=0.3 * step)
    assert find_blobs(img, model, 0)[0].shape == (0, 2)
    assert find_blobs(img, model, 2, roi=(700, 0, 800, 10))[0].shape == (0, 2)


def test_a_larger_marker_coloured_object_off_the_arms_line_gives_way_to_the_band() -> None:
    """A pink cushion below the left elbow, three times its band's area (sim scenario ``distractor``)."""
    rng = np.random.default_rng(3)
    img = draw_tpose(rng)
    r, g, b = COLOURS["left_elbow"]
    cv2.ellipse(img, (440, 300), (40, 22), 0, 0, 360, (b, g, r), -1)
    found = detect_tpose(img, ColourModel(COLOURS))
    le = MARKERS.index("left_elbow")
    np.testing.assert_allclose(found[le], np.array(CENTRES[le]) + 0.5, atol=0.6)
    np.testing.assert_allclose(found, np.array(CENTRES, float) + 0.5, atol=0.6)
