"""The colour model: features, eq. 2 with circular hue, eq. 3, masks."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from armcap.colour import ColourModel, SlotDistance
from armcap.markers import MARKERS, REFERENCE_COLOURS, parse_colour

COLOURS = {name: parse_colour(REFERENCE_COLOURS[name]) for name in MARKERS}


def hsv_pixel(h: int, s: int, v: int) -> np.ndarray:
    """The BGR pixel of an OpenCV HSV triple, as (1, 3) uint8."""
    return cv2.cvtColor(np.array([[[h, s, v]]], np.uint8), cv2.COLOR_HSV2BGR)[0]


def test_reference_matches_opencv() -> None:
    model = ColourModel(COLOURS)
    assert model.reference.shape == (6, 6)
    # right_hand #c8282d: OpenCV gives HSV (179, 204, 200), YCrCb (88, 208, 104).
    np.testing.assert_allclose(model.reference[0], [179, 204, 200, 88, 208, 104])
    # Shared colours share a group, in order of first appearance.
    assert list(model.group) == [0, 1, 2, 1, 2, 3]
    assert model.members(2) == [2, 4]
    assert model.group_reference.shape == (4, 6)


def test_hex_strings_accepted_and_missing_marker_rejected() -> None:
    assert np.array_equal(ColourModel(REFERENCE_COLOURS).reference, ColourModel(COLOURS).reference)
    with pytest.raises(ValueError, match="left_hand"):
        ColourModel({k: v for k, v in COLOURS.items() if k != "left_hand"})


def test_each_reference_colour_ranks_its_marker_first() -> None:
    model = ColourModel(COLOURS)
    bgr = model.rgb[:, ::-1].copy()
    feats = model.features(bgr)
    dist = np.stack([model.distance(feats, m) for m in range(6)], axis=1)  # (pixel, marker)
    for i in range(6):
        best = set(np.flatnonzero(dist[i] == dist[i].min()))
        assert best == set(model.members(i))
        assert dist[i, i] == pytest.approx(0.0, abs=1e-4)


@pytest.mark.parametrize("hue", [178, 179, 0, 2, 4])
def test_red_matches_across_the_hue_wrap(hue: int) -> None:
    model = ColourModel(COLOURS)
    feats = model.features(hsv_pixel(hue, 204, 200))
    dist = np.array([model.distance(feats, m)[0] for m in range(6)])
    assert int(np.argmin(dist)) == 0
    # Only the few hue units across the wrap count, not ~177.
    assert dist[0] < 25.0


def test_hue_term_is_weighted_by_saturation() -> None:
    model = ColourModel(COLOURS)
    ref = model.reference[0].astype(np.float32)
    grey_a = ref.copy()
    grey_a[1] = 0.0
    grey_b = grey_a.copy()
    grey_b[0] = (ref[0] + 90) % 180  # opposite hue, but no saturation
    da, db = model.distance(np.stack([grey_a, grey_b]), 0)
    assert da == pytest.approx(db)
    sat = ref.copy()
    sat[0] = (ref[0] + 90) % 180  # opposite hue, full saturation: the whole 90 counts
    assert model.distance(sat, 0) == pytest.approx(90.0, abs=1e-3)


def test_distance_broadcasts_marker_indices() -> None:
    model = ColourModel(COLOURS)
    feats = np.broadcast_to(model.reference.astype(np.float32), (4, 6, 6))
    d = model.distance(feats, np.arange(6)[None, :])
    assert d.shape == (4, 6)
    np.testing.assert_allclose(d, 0.0, atol=1e-4)
    with pytest.raises(ValueError):
        model.distance(np.zeros((3, 5), np.float32), 0)


def test_likelihood_is_eq3() -> None:
    s = 30.0
    w = ColourModel.likelihood(np.array([0.0, 30.0, 60.0]), s)
    np.testing.assert_allclose(w, np.exp(-0.5 * np.array([0, 1, 4])) / (np.sqrt(2 * np.pi) * s))
    with pytest.raises(ValueError):
        ColourModel.likelihood(1.0, 0.0)


def test_features_of_pixels_equal_features_of_image() -> None:
    rng = np.random.default_rng(1)
    img = rng.integers(0, 256, (7, 9, 3), dtype=np.uint8)
    model = ColourModel(COLOURS)
    whole = model.features_image(img)
    some = model.features(img.reshape(-1, 3)).reshape(7, 9, 6)
    np.testing.assert_array_equal(whole, some)
    with pytest.raises(ValueError):
        model.features(img.astype(np.float32))


def test_mask_marks_exactly_the_marker_disc() -> None:
    model = ColourModel(COLOURS)
    img = np.full((60, 80, 3), 90, np.uint8)
    b, g, r = (int(c) for c in model.rgb[5][::-1])
    cv2.circle(img, (40, 30), 10, (b, g, r), -1)
    mask = model.mask(img, 5, 40.0)
    expected = np.all(img == (b, g, r), axis=2)
    assert np.array_equal(mask, expected)
    assert not model.mask(img, 0, 40.0).any()


def test_shading_counts_half_in_v_and_y() -> None:
    model = ColourModel(COLOURS)
    full = ColourModel(COLOURS, value_weight=1.0, luma_weight=1.0)
    lit = model.rgb[5].astype(float)  # blue glove
    shaded = np.round(lit * 0.7).astype(np.uint8)[::-1].copy()  # 30 % darker, BGR
    f = model.features(shaded[None])
    d_half, d_full = model.distance(f, 5)[0], full.distance(f, 5)[0]
    assert d_half < 60.0 < d_full  # within 2 sigma only with the V term halved
    dv, dy = model.reference[5, 2:4] - f[0, 2:4]
    assert d_full**2 - d_half**2 == pytest.approx(0.75 * (dv**2 + dy**2), rel=1e-3)
    with pytest.raises(ValueError):
        ColourModel(COLOURS, value_weight=-1.0)
    with pytest.raises(ValueError):
        ColourModel(COLOURS, luma_weight=-1.0)


def test_slot_distance_equals_sq_distance() -> None:
    rng = np.random.default_rng(9)
    for weight in (0.5, 1.0):
        model = ColourModel(COLOURS, value_weight=weight, luma_weight=1.5 - weight)
        markers = np.tile(np.arange(6), 2)
        slots = SlotDistance(model, markers, 50)
        pix = rng.integers(0, 256, (1, 12 * 50, 3), dtype=np.uint8)
        pix[0, :6] = model.rgb[:, ::-1]  # exact marker colours too
        ref = model.sq_distance(model.features(pix[0]).reshape(12, 50, 6), markers[:, None]).ravel()
        np.testing.assert_allclose(slots(pix), ref, rtol=1e-5, atol=1e-2)
        some = np.array([1, 4, 11])
        sub = pix.reshape(12, 50, 3)[some].reshape(1, -1, 3)
        np.testing.assert_allclose(slots(sub, some), ref.reshape(12, 50)[some].ravel(), rtol=1e-5, atol=1e-2)


def test_distance_image_fast_path_equals_features_path() -> None:
    rng = np.random.default_rng(10)
    img = rng.integers(0, 256, (30, 40, 3), dtype=np.uint8)
    model = ColourModel(COLOURS)
    feats = model.features_image(img)
    for m in range(6):
        np.testing.assert_allclose(model.sq_distance_image(img, m), model.sq_distance(feats, m), rtol=1e-5, atol=1e-2)
        np.testing.assert_allclose(model.distance_image(img, m), model.distance_image(feats, m), rtol=1e-4, atol=1e-3)
        assert np.array_equal(model.mask(img, m, 80.0), model.mask(feats, m, 80.0))


def test_shared_pairs_of_the_reference_colours():
    from armcap.colour import ColourModel
    from armcap.markers import INDEX, REFERENCE_COLOURS

    pairs = ColourModel(REFERENCE_COLOURS).shared_pairs()
    assert pairs == [(INDEX["right_elbow"], INDEX["left_shoulder"]), (INDEX["right_shoulder"], INDEX["left_elbow"])]


def test_a_lit_model_scales_the_colours_and_keeps_the_groups() -> None:
    model = ColourModel(COLOURS)
    same = model.lit([1.0, 1.0, 1.0])
    np.testing.assert_array_equal(same.reference, model.reference)
    dim = model.lit([0.5, 0.5, 0.5])
    np.testing.assert_array_equal(dim.rgb, np.round(model.rgb * 0.5))
    np.testing.assert_array_equal(dim.group, model.group)
    with pytest.raises(ValueError):
        model.lit([1.0, 0.0, 1.0])
