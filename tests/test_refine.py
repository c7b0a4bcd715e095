"""Blob-centre refinement: shaded markers drawn with cv2, exact centres asserted."""

import cv2
import numpy as np
import pytest

from armcap.colour import ColourModel
from armcap.markers import INDEX, REFERENCE_COLOURS, parse_colour
from armcap import refine
from armcap.refine import BlobRefiner, blob_centre, refine_views

COLOURS = {k: parse_colour(v) for k, v in REFERENCE_COLOURS.items()}


def shaded_disc(image, centre, radius, rgb, dark=0.45):
    """A disc whose lower half is shaded to ``dark`` of its colour (light from above)."""
    h, w = image.shape[:2]
    yy, xx = np.mgrid[0:h, 0:w] + 0.5
    inside = (xx - centre[0]) ** 2 + (yy - centre[1]) ** 2 <= radius**2
    shade = np.clip(1.0 - (1.0 - dark) * (yy - (centre[1] - radius)) / (2 * radius), dark, 1.0)
    bgr = np.array(rgb[::-1], float)
    image[inside] = np.clip(bgr[None] * shade[inside][:, None], 0, 255).astype(np.uint8)


@pytest.fixture
def refiner():
    return BlobRefiner(ColourModel(COLOURS))


def test_shaded_glove_is_centred(refiner):
    img = np.full((240, 320, 3), 70, np.uint8)
    shaded_disc(img, (150.0, 100.0), 22, COLOURS["right_hand"])
    start = np.array([[146.0, 93.0]])  # an estimate pulled toward the lit side
    out, area = refiner.refine(img, start, [INDEX["right_hand"]])
    np.testing.assert_allclose(out[0], (150.0, 100.0), atol=0.3)
    assert area[0] == pytest.approx(np.pi * 22**2, rel=0.05)


def test_red_across_the_hue_wrap(refiner):
    img = np.full((120, 120, 3), 60, np.uint8)
    cv2.circle(img, (40, 60), 12, (20, 10, 200), -1)   # H = 177: red on the 180 side
    cv2.circle(img, (90, 60), 12, (10, 20, 200), -1)   # H = 3: red on the 0 side
    out, _ = refiner.refine(img, np.array([[38.0, 58.0], [92.0, 62.0]]), [0, 0])
    np.testing.assert_allclose(out, [[40.5, 60.5], [90.5, 60.5]], atol=0.3)


def test_window_at_the_border_and_missing_estimates(refiner):
    img = np.full((100, 100, 3), 60, np.uint8)
    cv2.circle(img, (5, 50), 10, COLOURS["left_hand"][::-1], -1)  # cut off by the left edge
    est = np.array([[6.0, 48.0], [np.nan, np.nan]])
    out, area = refiner.refine(img, est, [INDEX["left_hand"], INDEX["left_hand"]])
    ys, xs = np.nonzero(np.all(img == COLOURS["left_hand"][::-1], axis=-1))
    assert abs(out[0, 0] - 5.5) < 0.5 < abs(xs.mean() + 0.5 - 5.5)  # the circle, nearer than the centroid
    assert out[0, 1] == pytest.approx(50.5, abs=0.3)
    assert np.isnan(out[1]).all() and area[1] == 0


def test_refine_views_refines_each_camera_in_its_own_image(refiner):
    left, right = np.full((120, 160, 3), 60, np.uint8), np.full((100, 140, 3), 60, np.uint8)
    cv2.circle(left, (40, 60), 12, COLOURS["left_hand"][::-1], -1)
    cv2.circle(right, (100, 30), 12, COLOURS["left_hand"][::-1], -1)
    cv2.circle(right, (20, 70), 9, COLOURS["right_elbow"][::-1], -1)
    lit = BlobRefiner(ColourModel(COLOURS).lit(np.array([1.0, 1.0, 1.0])))
    est = np.array([[44.0, 57.0], [97.0, 33.0], [23.0, 68.0], [np.nan, np.nan]])
    markers = [INDEX["left_hand"], INDEX["left_hand"], INDEX["right_elbow"], INDEX["right_elbow"]]
    out, area = refine_views([refiner, lit], [left, right], est, [0, 1, 1, 1], markers)
    np.testing.assert_allclose(out[:3], [[40.5, 60.5], [100.5, 30.5], [20.5, 70.5]], atol=0.3)
    assert np.isnan(out[3]).all() and area[3] == 0
    alone = [refiner.refine(left, est[:1], markers[:1]), lit.refine(right, est[1:], markers[1:])]
    np.testing.assert_array_equal(out, np.concatenate([o for o, _ in alone]))
    np.testing.assert_array_equal(area, np.concatenate([a for _, a in alone]))
    with pytest.raises(ValueError, match="cameras must be in 0..1"):
        refine_views([refiner, lit], [left, right], est, [0, 1, 2, 1], markers)
    with pytest.raises(ValueError, match="one image per refiner"):
        refine_views([refiner, lit], [left], est, [0, 1, 1, 1], markers)


def band_behind_an_arm(image, centre, rgb):
    """A band 40 x 24 px seen side-on, its middle and right side hidden by a 14 px sleeve leaving it."""
    x, y = centre
    cv2.rectangle(image, (x - 20, y - 12), (x + 19, y + 11), rgb[::-1], -1)
    cv2.rectangle(image, (x - 4, y - 7), (x + 40, y + 6), (40, 40, 40), -1)


def test_a_band_half_hidden_by_its_arm_is_centred_on_its_outline(refiner):
    img = np.full((200, 240, 3), 70, np.uint8)
    band_behind_an_arm(img, (100, 100), COLOURS["left_elbow"])
    out, area = refiner.refine(img, np.array([[92.0, 99.0]]), [INDEX["left_elbow"]])
    ys, xs = np.nonzero(np.all(img == COLOURS["left_elbow"][::-1], axis=-1))
    assert xs.mean() + 0.5 < 96.0  # the crescent's centroid, 5 px off
    np.testing.assert_allclose(out[0], (100.0, 100.0), atol=1.0)
    assert area[0] == pytest.approx(len(xs), rel=0.1)


def test_a_blob_wider_than_its_marker_gives_its_centroid(refiner):
    img = np.full((200, 240, 3), 70, np.uint8)
    band_behind_an_arm(img, (100, 100), COLOURS["left_elbow"])
    cv2.rectangle(img, (80, 111), (130, 131), COLOURS["left_elbow"][::-1], -1)  # the room, joined below
    start = np.array([[92.0, 99.0]])
    wide, _ = refiner.refine(img, start, [INDEX["left_elbow"]], radius=[20.0])
    free, _ = refiner.refine(img, start, [INDEX["left_elbow"]])
    ys, xs = np.nonzero(np.all(img == COLOURS["left_elbow"][::-1], axis=-1))
    inside = (np.abs(xs - 92) < 32) & (np.abs(ys - 99) < 32)  # the blob as the window cuts it
    np.testing.assert_allclose(wide[0], (xs[inside].mean() + 0.5, ys[inside].mean() + 0.5), atol=1.0)
    assert free[0, 1] > 108.0 and np.abs(free[0] - wide[0]).max() > 2.0  # unlimited: the circle round both
    with pytest.raises(ValueError, match="radius"):
        refiner.refine(img, start, [INDEX["left_elbow"]], radius=[1.0, 2.0])


def test_a_blob_beside_the_estimate_that_runs_out_of_its_window_is_looked_at_again(refiner, monkeypatch):
    """A filter's particles have slid off their band: the window round them holds a sliver of it."""
    img = np.full((200, 240, 3), 70, np.uint8)
    rgb = COLOURS["left_elbow"]
    cv2.rectangle(img, (80, 88), (119, 111), rgb[::-1], -1)  # a band centred on (100, 100)
    beside = np.array([[147.0, 104.0]])  # its window (115-179) holds columns 115-119 of it
    out, area = refiner.refine(img, beside, [INDEX["left_elbow"]])
    np.testing.assert_allclose(out[0], (100.0, 100.0), atol=0.6)
    assert area[0] == 40 * 24
    on = np.array([[110.0, 100.0]])  # on the band: its window is not moved (the band fits it)
    np.testing.assert_allclose(refiner.refine(img, on, [INDEX["left_elbow"]])[0], [[100.0, 100.0]], atol=0.6)
    monkeypatch.setattr(refine, "LOOKS", 1)  # one window: the sliver's centre
    once, cut = refiner.refine(img, beside, [INDEX["left_elbow"]])
    assert 115.0 < once[0, 0] < 120.0 and cut[0] == 5 * 24


def test_blob_centre():
    xs, ys = np.meshgrid(np.arange(10), np.arange(4))
    np.testing.assert_allclose(blob_centre(xs.ravel(), ys.ravel()), (4.5, 1.5), atol=1e-3)
    keep = (xs.ravel() < 3) | (ys.ravel() == 0)  # a comb: the outline kept, most of the rest gone
    np.testing.assert_allclose(blob_centre(xs.ravel()[keep], ys.ravel()[keep]), (4.5, 1.5), atol=0.1)
    np.testing.assert_allclose(blob_centre(xs.ravel(), ys.ravel(), limit=2.0), (4.5, 1.5), atol=1e-9)
    lop = xs.ravel() < 2
    np.testing.assert_allclose(blob_centre(xs.ravel()[~lop], ys.ravel()[~lop], limit=1.0),
                               (xs.ravel()[~lop].mean(), 1.5), atol=1e-6)


def test_circle_round_row_ends_is_the_circle_round_every_pixel(refiner):
    rng = np.random.default_rng(3)
    colour = COLOURS["right_elbow"][::-1]
    for _ in range(20):
        img = np.full((160, 160, 3), 70, np.uint8)
        corners = rng.uniform(55, 105, size=(7, 2)).astype(np.int32)  # an irregular, often concave blob
        cv2.fillPoly(img, [corners], colour)
        cv2.circle(img, tuple(int(v) for v in corners[0]), 6, colour, -1)
        inside = np.all(img == colour, axis=-1).astype(np.uint8)
        ys, xs = np.nonzero(inside)
        start = np.array([[xs[len(xs) // 2] + 0.5, ys[len(ys) // 2] + 0.5]])
        out, area = refiner.refine(img, start, [INDEX["right_elbow"]])
        # What the refiner circles: the opened blob, in the window (both cut alike).
        x0, y0 = int(start[0, 0]) - 32, int(start[0, 1]) - 32
        core = cv2.dilate(cv2.erode(inside[y0:y0 + 64, x0:x0 + 64], np.ones((2, 2), np.uint8), anchor=(0, 0)),
                          np.ones((2, 2), np.uint8), anchor=(1, 1))
        cy, cx = np.nonzero(core)
        np.testing.assert_allclose(out[0], blob_centre(cx, cy) + 0.5 + (x0, y0), atol=1e-3)
        assert area[0] == np.count_nonzero(inside[y0:y0 + 64, x0:x0 + 64])


def test_nearest_blob_when_estimate_falls_between(refiner):
    img = np.full((120, 160, 3), 60, np.uint8)
    cv2.circle(img, (50, 60), 8, COLOURS["left_elbow"][::-1], -1)
    cv2.circle(img, (80, 60), 8, COLOURS["left_elbow"][::-1], -1)
    out, _ = refiner.refine(img, np.array([[60.0, 60.0]]), [INDEX["left_elbow"]])
    np.testing.assert_allclose(out[0], (50.5, 60.5), atol=0.3)


def test_no_blob_keeps_the_estimate(refiner):
    img = np.full((100, 100, 3), 60, np.uint8)
    out, area = refiner.refine(img, np.array([[50.0, 50.0]]), [INDEX["right_elbow"]])
    np.testing.assert_array_equal(out, [[50.0, 50.0]])
    assert area[0] == 0


def test_grey_marker_is_left_alone():
    colours = dict(COLOURS, right_hand=(128, 128, 128))
    refiner = BlobRefiner(ColourModel(colours))
    img = np.full((100, 100, 3), 60, np.uint8)
    cv2.circle(img, (50, 50), 10, (128, 128, 128), -1)
    out, _ = refiner.refine(img, np.array([[44.0, 44.0]]), [INDEX["right_hand"]])
    np.testing.assert_array_equal(out, [[44.0, 44.0]])


def test_shape_checks(refiner):
    with pytest.raises(ValueError, match="centres"):
        refiner.refine(np.zeros((10, 10, 3), np.uint8), np.zeros((2, 3)), [0, 0])


def test_two_touching_same_coloured_bands_are_split_between_their_markers(refiner):
    img = np.full((240, 320, 3), 70, np.uint8)
    pink = COLOURS["right_shoulder"][::-1]
    cv2.circle(img, (140, 120), 12, pink, -1)
    cv2.circle(img, (163, 120), 14, pink, -1)  # overlapping: one blob
    joined, _ = refiner.refine(img, np.array([[140.5, 120.5]]), [INDEX["right_shoulder"]])
    assert joined[0, 0] > 145.0  # the blob's centre, off both
    sides = refiner.split(img, np.array([[139.0, 122.0], [165.0, 119.0]]), INDEX["right_shoulder"])
    assert sides is not None
    centres, area = sides
    np.testing.assert_allclose(centres, [[140.5, 120.5], [163.5, 120.5]], atol=1.0)
    assert area[1] > area[0] > 0.8 * np.pi * 12**2
    # The blob is measured in one window round both anchors: it has exactly the two discs' pixels.
    mask = np.zeros(img.shape[:2], np.uint8)
    cv2.circle(mask, (140, 120), 12, 255, -1)
    cv2.circle(mask, (163, 120), 14, 255, -1)
    pixels = int(np.count_nonzero(mask))
    assert area.sum() == pixels
    anchors = np.array([[139.0, 122.0], [165.0, 119.0]])
    assert refiner.split(img, anchors, INDEX["right_shoulder"], min_area=pixels) is not None
    assert refiner.split(img, anchors, INDEX["right_shoulder"], min_area=pixels + 1) is None
    assert refiner.shared(img, anchors, INDEX["right_shoulder"])
    apart = np.full_like(img, 70)
    cv2.circle(apart, (100, 120), 12, pink, -1)
    cv2.circle(apart, (200, 120), 14, pink, -1)
    assert refiner.split(apart, np.array([[100.0, 120.0], [200.0, 120.0]]), INDEX["right_shoulder"]) is None
    assert not refiner.shared(apart, np.array([[100.0, 120.0], [200.0, 120.0]]), INDEX["right_shoulder"])
    assert refiner.split(img, np.array([[np.nan, 0.0], [165.0, 119.0]]), INDEX["right_shoulder"]) is None
    with pytest.raises(ValueError, match="anchors"):
        refiner.split(img, np.zeros((3, 2)), INDEX["right_shoulder"])


def test_what_shows_of_a_band_behind_its_twin_is_the_blob_less_the_front_disc(refiner):
    """A pink shoulder band (radius 12, centre 140.5) half behind a pink elbow band (radius 14, 152.5)."""
    img = np.full((240, 320, 3), 70, np.uint8)
    pink = COLOURS["right_shoulder"][::-1]
    cv2.circle(img, (140, 120), 12, pink, -1)
    cv2.circle(img, (152, 120), 14, pink, -1)
    front = np.array([152.5, 120.5])
    for where in (front, front - (3.0, 0.0)):  # the elbow band's centre, or an estimate pulled toward the shoulder
        shows = refiner.beside(img, where, 14.0, [142.0, 121.0], INDEX["right_shoulder"])
        assert shows is not None
        np.testing.assert_allclose(shows[2], front, atol=0.5)  # the circle round the elbow's side of the blob
    centre, pixels, disc = shows
    mask = np.zeros(img.shape[:2], np.uint8)
    cv2.circle(mask, (140, 120), 12, 255, -1)
    ys, xs = np.nonzero(mask)
    left = np.hypot(xs + 0.5 - disc[0], ys + 0.5 - disc[1]) > 14.0  # the shoulder's pixels outside the disc
    assert pixels == left.sum()
    np.testing.assert_allclose(centre, [xs[left].mean() + 0.5, ys[left].mean() + 0.5], atol=1e-9)
    assert centre[0] < 140.5 - 3.0  # the part that shows, off the shoulder's centre, away from the elbow
    # Covered by a nearer, larger elbow band: nothing shows.
    img[:] = 70
    cv2.circle(img, (140, 120), 12, pink, -1)
    cv2.circle(img, (142, 120), 17, pink, -1)
    assert refiner.beside(img, [142.5, 120.5], 17.5, [140.0, 121.0], INDEX["right_shoulder"]) is None
    with pytest.raises(ValueError, match="front"):
        refiner.beside(img, [1.0, 2.0, 3.0], 14.0, [142.0, 121.0], INDEX["right_shoulder"])


def test_blobs_in_a_region_keep_shaded_sides(refiner):
    img = np.full((200, 240, 3), 70, np.uint8)
    shaded_disc(img, (100.0, 100.0), 14, COLOURS["left_elbow"], dark=0.4)
    img[20:22, 20:21] = COLOURS["left_elbow"][::-1]  # a speck: under MIN_AREA
    cv2.circle(img, (200, 100), 10, COLOURS["left_elbow"][::-1], -1)  # outside the region
    centres, areas, reach = refiner.blobs(img, (0, 0, 160, 200), INDEX["left_elbow"])
    assert len(centres) == 1
    np.testing.assert_allclose(centres[0], (100.0, 100.0), atol=0.5)
    assert areas[0] == pytest.approx(np.pi * 14**2, rel=0.1)
    assert reach[0] == pytest.approx(14.0, abs=1.0)
    assert len(refiner.blobs(img, (300, 0, 400, 200), INDEX["left_elbow"])[0]) == 0  # off the image


def test_a_hue_nearer_another_colour_is_not_the_markers(refiner):
    """Pink (H 164) and the red glove (H 179) lie 15 apart: a hue of 173 is the glove's if it is as saturated."""
    img = np.full((120, 160, 3), 70, np.uint8)
    pink = INDEX["right_shoulder"]
    s, v = refiner.ranges[pink][0][0][1] + 60, 220
    glove = cv2.cvtColor(np.uint8([[[173, s, v]]]), cv2.COLOR_HSV2BGR)[0, 0]
    band = cv2.cvtColor(np.uint8([[[168, s, v]]]), cv2.COLOR_HSV2BGR)[0, 0]
    cv2.circle(img, (60, 60), 12, tuple(int(c) for c in band), -1)
    cv2.circle(img, (84, 60), 14, tuple(int(c) for c in glove), -1)  # touching the band
    out, area = refiner.refine(img, np.array([[62.0, 58.0]]), [pink])
    np.testing.assert_allclose(out[0], (60.5, 60.5), atol=0.5)  # the band alone, not band and glove
    assert area[0] == pytest.approx(np.pi * 12**2, rel=0.1)
    out, _ = refiner.refine(img, np.array([[86.0, 60.0]]), [INDEX["right_hand"]])
    np.testing.assert_allclose(out[0], (84.5, 60.5), atol=0.5)
    # As near the glove in hue but paler than the glove can be (a band's edge blended with skin): pink.
    pale = cv2.cvtColor(np.uint8([[[173, refiner.ranges[INDEX["right_hand"]][0][0][1] - 10, v]]]), cv2.COLOR_HSV2BGR)
    img[:] = 70
    cv2.circle(img, (60, 60), 12, tuple(int(c) for c in pale[0, 0]), -1)
    out, area = refiner.refine(img, np.array([[62.0, 58.0]]), [pink])
    np.testing.assert_allclose(out[0], (60.5, 60.5), atol=0.5)
    assert area[0] > 0


def test_an_estimate_inside_a_ring_takes_the_ring_not_a_piece_cut_off_it(refiner):
    """A band seen end on: a ring round the forearm, the sleeve's end covering one spot of it,
    which leaves a short piece apart. The estimate on the arm inside the ring is nearer that
    piece's centroid than the ring's, but the ring is the blob round it."""
    img = np.full((120, 160, 3), 70, np.uint8)
    pink = COLOURS["left_elbow"][::-1]
    cv2.circle(img, (80, 60), 20, pink, -1)
    cv2.circle(img, (80, 60), 13, (60, 90, 140), -1)  # the forearm's end inside it
    cv2.line(img, (80, 60), (100, 45), (40, 40, 40), 4)  # the sleeve cuts the ring twice ...
    cv2.line(img, (80, 60), (100, 75), (40, 40, 40), 4)  # ... leaving a piece on the right
    est = np.array([[88.0, 60.0]])  # on the arm, right of centre
    out, area = refiner.refine(img, est, [INDEX["left_elbow"]])
    np.testing.assert_allclose(out[0], (80.5, 60.5), atol=1.0)


def ring_in_two(image, centre, rgb):
    """A band seen end on (20 px out, 13 in, skin inside) with the forearm's skin across it, top to
    bottom: its left and right sides, apart."""
    x, y = centre
    cv2.circle(image, (x, y), 20, rgb[::-1], -1)
    cv2.circle(image, (x, y), 13, (120, 160, 210), -1)
    cv2.rectangle(image, (x - 6, y - 22), (x + 6, y + 22), (120, 160, 210), -1)


def test_a_ring_in_two_pieces_is_centred_on_its_outline(refiner):
    img = np.full((120, 160, 3), 70, np.uint8)
    ring_in_two(img, (80, 60), COLOURS["left_elbow"])
    est = np.array([[96.0, 60.0]])  # on the right piece
    alone, one = refiner.refine(img, est, [INDEX["left_elbow"]])
    assert alone[0, 0] > 86.0  # the right piece's own circle, 8 px off
    out, area = refine_views([refiner], [img], est, [0], [INDEX["left_elbow"]], outline=[22.0])
    np.testing.assert_allclose(out[0], (80.5, 60.5), atol=1.0)
    assert area[0] > 1.8 * one[0]  # both pieces (the window round the estimate cuts the left one's edge)


def test_pieces_that_do_not_fit_the_outline_or_are_specks_stay_apart(refiner):
    img = np.full((120, 200, 3), 70, np.uint8)
    ring_in_two(img, (80, 60), COLOURS["left_elbow"])
    pink = COLOURS["left_elbow"][::-1]
    est = np.array([[96.0, 60.0]])
    too_small, _ = refine_views([refiner], [img], est, [0], [INDEX["left_elbow"]], outline=[15.0])
    alone, _ = refiner.refine(img, est, [INDEX["left_elbow"]])
    np.testing.assert_allclose(too_small, alone)
    right = np.zeros_like(img)
    cv2.circle(right, (80, 60), 20, (255, 255, 255), -1)
    img[:, :80][right[:, :80].any(axis=-1)] = 70  # only the right piece left ...
    img[57:60, 70:73] = pink  # ... and a speck (9 px) inside its outline
    cv2.circle(img, (150, 60), 12, pink, -1)  # another band, 50 px away
    out, area = refine_views([refiner], [img], est, [0], [INDEX["left_elbow"]], outline=[22.0])
    np.testing.assert_allclose(out, refiner.refine(img, est, [INDEX["left_elbow"]])[0])
    with pytest.raises(ValueError, match="outline"):
        refine_views([refiner], [img], est, [0], [INDEX["left_elbow"]], outline=[22.0, 1.0])
