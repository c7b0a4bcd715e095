"""Same-coloured markers swapped in one camera are found from the other camera."""

import cv2
import numpy as np
import pytest

from armcap.calibration.dlt import solve_dlt
from armcap.calibration.poses import POSE_TARGETS
from armcap.identity import SLIVER, epipolar_distance, find_swaps, fundamental, nearer_twins, placed_on_slivers
from armcap.chains import NOMINAL
from armcap.markers import INDEX

K = np.array([[450.0, 0.0, 320.0], [0.0, 450.0, 240.0], [0.0, 0.0, 1.0]])
RS, LE = INDEX["right_shoulder"], INDEX["left_elbow"]


def camera(centre):
    z = -np.asarray(centre, float) / np.linalg.norm(centre)
    x = np.cross(z, [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    r = np.stack([x, np.cross(z, x), z])
    return cv2.Rodrigues(r)[0].ravel(), -r @ np.asarray(centre, float)


CAMS = [camera([120.0, 30.0, 420.0]), camera([-140.0, 10.0, 400.0])]


def project(points):
    return np.stack([cv2.projectPoints(points.reshape(-1, 1, 3), r, t, K, None)[0].reshape(-1, 2) + 0.5
                     for r, t in CAMS])


def params():
    rng = np.random.default_rng(1)
    world = rng.uniform(-200, 200, (30, 3))
    uv = project(world)
    return np.stack([solve_dlt(world, uv[c]) for c in range(2)])


def test_epipolar_distance_is_zero_for_true_correspondences():
    p = params()
    f = fundamental(*p)
    uv = project(POSE_TARGETS[2])
    d = epipolar_distance(f, uv[0], uv[1])
    assert np.all(d < 1e-6)
    wrong = epipolar_distance(f, uv[0, [RS]], uv[1, [LE]])
    assert wrong[0] > 20.0
    assert np.isnan(epipolar_distance(f, np.full((1, 2), np.nan), uv[1, :1]))[0]


def test_a_swap_in_either_camera_is_found_and_located():
    p = params()
    f = fundamental(*p)
    previous = POSE_TARGETS[2].copy()
    pairs = [(RS, LE), (INDEX["right_elbow"], INDEX["left_shoulder"])]
    uv = project(POSE_TARGETS[2] + [0.0, 2.0, 0.0])  # a moment later, a little higher
    assert find_swaps(p, f, uv, previous, pairs) == []
    for cam in (0, 1):
        swapped = uv.copy()
        swapped[cam, [RS, LE]] = swapped[cam, [LE, RS]]
        assert find_swaps(p, f, swapped, previous, pairs) == [(cam, RS, LE)]


def test_one_lost_twin_on_the_others_blob():
    """Camera 0: left_elbow lost, right_shoulder's filter on the left elbow's blob."""
    p = params()
    f = fundamental(*p)
    uv = project(POSE_TARGETS[2])
    bad = uv.copy()
    bad[0, RS] = uv[0, LE]
    bad[0, LE] = np.nan
    swaps = find_swaps(p, f, bad, POSE_TARGETS[2], [(RS, LE)])
    assert swaps == [(0, RS, LE)]


def test_a_view_is_not_handed_to_a_lost_twin_unless_the_labels_misfit_clearly():
    """A frame of a simulated calibration (pose 2): the right shoulder, its band cut by the arm in
    front, is seen by camera 0 alone as tracked; the left elbow is lost there, and camera 1 sees it
    on one epipolar line with the shoulder. Handing it the shoulder's view fits the body a little
    better, because the shoulder's two slivers put it off in depth: it is still the shoulder's."""
    p = np.array([[1.0917, -0.020347, -0.962786, 319.374551, -0.117788, -1.160564, -0.662672, 255.958269,
                   -0.000269, 0.000094, -0.002648],
                  [1.329904, -0.025868, -0.609136, 313.645969, 0.084751, -1.154414, -0.688206, 264.602912,
                   0.000544, 0.000096, -0.002619]])
    nan = np.nan
    points = np.array([[[198.335656, 261.534423], [237.690504, 259.756863], [262.983757, 251.004295],
                        [nan, nan], [nan, nan], [372.676366, 256.923792]],
                       [[269.689288, 268.212155], [252.914306, 267.029779], [242.875334, 267.037923],
                        [370.643162, 262.57646], [398.357391, 261.767284], [442.039142, 261.161838]]])
    previous = np.array([[-49.103078, 0.633303, 147.815414], [-53.598232, -0.021713, 59.626185],
                         [-53.746736, 3.355663, -18.995622], [nan, nan, nan], [nan, nan, nan],
                         [41.585157, -0.740982, 151.306293]])
    lengths = np.array([100.526896, 72.123897, 74.323021, 72.795491, 75.290537])
    pairs = [(1, 3), (RS, LE)]
    assert find_swaps(p, fundamental(*p), points, previous, pairs, lengths) == []
    # The shoulder's filter on the elbow's own blob in camera 0 misfits clearly: that view is handed.
    moved = points.copy()
    moved[0, RS] = (378.0, 254.0)  # where camera 0 sees the left elbow
    assert find_swaps(p, fundamental(*p), moved, previous, pairs, lengths) == [(0, RS, LE)]


def test_a_view_is_not_handed_to_a_lost_twin_lined_up_behind_it(monkeypatch):
    """Crossing seed 15, frame 295 (captured from `armcap process`): the left elbow crosses in front
    of the right shoulder, of its colour, which both cameras have lost behind it. As tracked the
    elbow misfits its segments (its right camera view is off), and its left camera view handed to
    the shoulder fits the body better; but both markers' last positions project onto that view,
    the shoulder's 7% farther from the camera. Lined up, a camera sees the nearer one: the view
    stays the elbow's."""
    nan = np.nan
    p = np.array([[0.925253, 0.024718, -0.969277, 327.120249, -0.04732, -1.066723, -0.597599, 249.491542,
                   -0.000373, -0.000047, -0.002553],
                  [1.134819, 0.007311, -0.626725, 315.825976, 0.104393, -1.048347, -0.553714, 255.170007,
                   0.000343, -0.000056, -0.002409]])
    points = np.array([[[185.061731, 336.814623], [252.768539, 305.040624], [nan, nan],
                        [372.059548, 251.793651], [285.662168, 243.333879], [266.982986, 248.002843]],
                       [[169.280343, 351.314642], [231.252815, 312.797166], [nan, nan],
                        [365.477947, 257.077897], [274.021771, 240.00054], [249.580144, 254.984382]]])
    previous = np.array([[-129.757522, -87.250874, 20.835744], [-81.75817, -64.451867, -34.022823],
                         [-50.307589, -6.589661, -12.344101], [42.682377, 0.954387, 27.580741],
                         [-39.172758, 6.690831, 11.77092], [-63.839186, 0.766011, -26.158612]])
    current = np.array([[-131.168445, -87.418327, 17.406701], [-81.105035, -62.804389, -33.018812],
                        [nan, nan, nan], [42.661288, 0.653527, 25.964134], [-40.321256, 9.044301, 0.666826],
                        [-63.52902, -1.895017, -17.54093]])
    lengths = np.array([100.971673, 76.077732, 75.037759, 77.388262, 75.533336])
    pairs = [(1, 3), (RS, LE)]
    f = fundamental(*p)
    assert find_swaps(p, f, points, previous, pairs, lengths, current=current) == []
    import armcap.identity as identity  # without the lined-up rule, the body's fit hands it over
    monkeypatch.setattr(identity, "_hands_back", lambda *args: False)
    assert find_swaps(p, f, points, previous, pairs, lengths, current=current) == [(0, RS, LE)]


def test_a_view_on_something_else_is_the_one_dropped():
    """Camera 1's right-hand filter sits on a red mug: camera 1 is wrong, camera 0 is not."""
    from armcap.calibration.triangulate import triangulate
    from armcap.identity import wrong_views

    p = params()
    body = POSE_TARGETS[3]  # elbows in
    uv = project(body + [0.0, 1.0, 0.0])
    for cam in (0, 1):
        bad = uv.copy()
        bad[cam, INDEX["right_hand"]] += [45.0, 30.0]
        _, err, _ = triangulate(p, bad)
        wrong = wrong_views(p, bad, err, body, NOMINAL)
        expected = np.zeros((2, 6), bool)
        expected[cam, INDEX["right_hand"]] = True
        np.testing.assert_array_equal(wrong, expected)
    # Views that agree, or a marker with no earlier position, drop nothing.
    _, err, _ = triangulate(p, uv)
    assert not wrong_views(p, uv, err, body, NOMINAL).any()
    bad = uv.copy()
    bad[0, INDEX["right_hand"]] += [45.0, 30.0]
    _, err, _ = triangulate(p, bad)
    # Without an earlier position or a neighbour seen, nothing tells which view is wrong.
    lone = bad.copy()
    lone[:, INDEX["right_elbow"]] = np.nan
    _, err, _ = triangulate(p, lone)
    assert not wrong_views(p, lone, err, np.full((6, 3), np.nan), NOMINAL).any()


def test_of_two_views_that_disagree_the_sliver_goes():
    """An elbow mostly hidden behind its glove in one camera: what is left of it there is the wrong view."""
    from armcap.calibration.triangulate import triangulate
    from armcap.identity import SLIVER, wrong_views

    p = params()
    body = POSE_TARGETS[3]
    re = INDEX["right_elbow"]
    uv = project(body)
    uv[1, re] += [20.0, 25.0]  # the two views of the band disagree
    uv[0, re] += [25.0, -10.0]
    _, err, _ = triangulate(p, uv)
    # Alone, the body decides: camera 1's view fits it worse.
    assert wrong_views(p, uv, err, body, NOMINAL)[:, re].tolist() == [False, True]
    for sliver_in in (0, 1):  # the view that shows a sliver of the band goes, whatever the body says
        shown = np.ones((2, 6))
        shown[sliver_in, re] = 0.5 * SLIVER
        wrong = wrong_views(p, uv, err, body, NOMINAL, shown=shown)
        assert np.flatnonzero(wrong[:, re]).tolist() == [sliver_in] and wrong.sum() == 1
    shown[:, re] = 0.5 * SLIVER  # both slivers, or not measured: the body decides again
    assert wrong_views(p, uv, err, body, NOMINAL, shown=shown)[:, re].tolist() == [False, True]
    shown[:, re] = np.nan
    assert wrong_views(p, uv, err, body, NOMINAL, shown=shown)[:, re].tolist() == [False, True]


def test_a_sliver_that_disagrees_less_than_the_reject_threshold_still_goes():
    """A hidden marker's filter on a piece of its twin's cut band meets the other view well enough for a full view."""
    from armcap.calibration.triangulate import triangulate
    from armcap.identity import AGREE_PX, REJECT_PX, SLIVER, wrong_views

    p = params()
    body = POSE_TARGETS[3]
    re = INDEX["right_elbow"]
    uv = project(body)
    uv[0, re] += [0.0, 16.0]  # across the epipolar lines: the views meet AGREE_PX..REJECT_PX off
    _, err, _ = triangulate(p, uv)
    assert AGREE_PX < err[re] < REJECT_PX
    shown = np.ones((2, 6))
    assert not wrong_views(p, uv, err, body, NOMINAL, shown=shown).any()  # two full views: kept
    shown[0, re] = 0.5 * SLIVER
    wrong = wrong_views(p, uv, err, body, NOMINAL, shown=shown)
    assert np.flatnonzero(wrong[:, re]).tolist() == [0] and wrong.sum() == 1
    shown[0, re] = 0.0  # no share measured (its band and its twin's, told apart by colour alone): kept
    assert not wrong_views(p, uv, err, body, NOMINAL, shown=shown).any()
    uv = project(body)  # a sliver whose views agree stays
    _, err, _ = triangulate(p, uv)
    assert not wrong_views(p, uv, err, body, NOMINAL, shown=shown).any()


def test_a_marker_on_its_twin_in_3d_is_the_one_that_misfits_its_chain():
    """The left elbow's filters stayed on the right shoulder after the elbow passed in front of it."""
    from armcap.identity import CROWDED, crowded_twins

    body = POSE_TARGETS[3]
    assert not crowded_twins(body, [(RS, LE)], NOMINAL).any()
    x = body.copy()
    x[LE] = body[RS] + [4.0, 3.0, 2.0]
    assert np.flatnonzero(crowded_twins(x, [(RS, LE)], NOMINAL)).tolist() == [LE]
    shown = np.ones((2, 6))
    assert np.flatnonzero(crowded_twins(x, [(RS, LE)], NOMINAL, shown)).tolist() == [LE]
    shown[1, RS] = 0.2  # camera 1 sees only a sliver of the shoulder: the elbow is in front of it
    assert not crowded_twins(x, [(RS, LE)], NOMINAL, shown).any()
    x[LE] = body[RS] + [CROWDED + 1.0, 0.0, 0.0]  # apart by more than two bands' thickness
    assert not crowded_twins(x, [(RS, LE)], NOMINAL).any()
    x[LE] = np.nan
    assert not crowded_twins(x, [(RS, LE)], NOMINAL).any()


def test_a_pair_swapped_in_both_cameras_is_found_from_the_lengths():
    p = params()
    f = fundamental(*p)
    body = POSE_TARGETS[3]  # elbows in: the left elbow hangs far below the right shoulder
    uv = project(body)
    swapped = uv.copy()
    swapped[:, [RS, LE]] = swapped[:, [LE, RS]]
    assert find_swaps(p, f, swapped, body, [(RS, LE)]) == [(0, RS, LE), (1, RS, LE)]
    assert find_swaps(p, f, uv, body, [(RS, LE)]) == []
    # A swap that has lasted: the last positions are the swapped ones, yet the labels go back.
    lasted = body.copy()
    lasted[[RS, LE]] = body[[LE, RS]]
    assert find_swaps(p, f, swapped, lasted, [(RS, LE)]) == [(0, RS, LE), (1, RS, LE)]


def test_a_marker_both_cameras_lost_is_found_among_its_colours_blobs():
    """The left elbow, lost in both views, among pink blobs: the right shoulder and a pink cushion."""
    from armcap.identity import locate

    p = params()
    body = POSE_TARGETS[3].copy()
    cushion = np.array([[60.0, -40.0, -60.0]])
    truth = project(np.concatenate([body, cushion]))  # (2, 7, 2)
    pink = [truth[c, [RS, LE, 6]][[2, 0, 1] if c else [0, 1, 2]] for c in range(2)]
    position = body.copy()
    position[LE] = np.nan
    found = locate(p, pink, LE, position, NOMINAL, twins=[RS, LE])
    assert found is not None
    x, (i0, i1) = found
    np.testing.assert_allclose(x, body[LE], atol=1e-6)
    assert (i0, i1) == (1, 2)
    # Without its neighbours known, or without its blob, it is not found.
    unknown = position.copy()
    unknown[[INDEX["left_shoulder"], INDEX["left_hand"]]] = np.nan
    assert locate(p, pink, LE, unknown, NOMINAL, twins=[RS, LE]) is None
    assert locate(p, [b[[0, 2]] if c == 0 else b[[0, 1]] for c, b in enumerate(pink)], LE, position, NOMINAL,
                  twins=[RS, LE]) is None


def test_where_two_same_coloured_markers_line_up_the_view_is_the_nearer_ones():
    """The right elbow crosses in front of the left shoulder; camera 0 sees one blob."""
    p = params()
    body = POSE_TARGETS[2].copy()
    re, ls = INDEX["right_elbow"], INDEX["left_shoulder"]
    ray = body[ls] - np.array([120.0, 30.0, 420.0])  # camera 0 -> left shoulder
    body[re] = body[ls] - 0.12 * ray  # on that ray, in front of the shoulder
    uv = project(body)
    seen = uv.copy()
    seen[0, re] = np.nan  # camera 0 tracks the blob as the shoulder's, the elbow lost
    assert nearer_twins(p, seen, body, [(re, ls)]) == [(0, ls, re)]
    behind = body.copy()
    behind[re] = body[ls] + 0.12 * ray  # the elbow behind the shoulder instead: the view stands
    seen = project(behind)
    seen[0, re] = np.nan
    assert nearer_twins(p, seen, behind, [(re, ls)]) == []
    far = uv.copy()
    far[0, re] = np.nan
    far[0, ls] += 30.0  # the view is nowhere near the elbow's projection
    assert nearer_twins(p, far, body, [(re, ls)]) == []


def test_views_that_meet_where_the_body_cannot_be_are_dropped():
    """Both cameras follow the left elbow onto one object 120 units above it: the views meet, the arm breaks."""
    from armcap.calibration.triangulate import triangulate
    from armcap.chains import implausible
    from armcap.identity import wrong_views

    p = params()
    body = POSE_TARGETS[0]  # T-pose
    le = INDEX["left_elbow"]
    moved = body.copy()
    moved[le] += [0.0, 120.0, 0.0]
    uv = project(body)
    uv[:, le] = project(moved)[:, le]
    x, err, _ = triangulate(p, uv)
    assert err[le] < 1.0  # the two views agree
    broken = implausible(x, NOMINAL)
    assert broken.tolist() == [False, False, False, False, True, False]
    wrong = wrong_views(p, uv, err, body, NOMINAL, broken=broken)
    assert wrong[:, le].all() and wrong.sum() == 2  # neither view alone fits: both go
    one = uv.copy()
    one[1, le] = project(body)[1, le]  # camera 1 is right after all: only camera 0's view goes
    x, err, _ = triangulate(p, one)
    wrong = wrong_views(p, one, err, body, NOMINAL, broken=np.eye(6, dtype=bool)[le])
    assert wrong[:, le].tolist() == [True, False]


def test_a_marker_placed_from_a_sliver_alone_is_not_worth_reporting():
    placed = np.array([True, True, True, False, False, False])
    points = np.ones((2, 6, 2))
    points[1, :3] = np.nan  # markers 0-2 seen by camera 0 alone
    shown = np.ones((2, 6))
    shown[0, 0] = SLIVER / 2  # a sliver: a limb in front
    shown[0, 1] = np.nan  # not known
    shown[1, 2] = 0.0  # the lost view's does not count
    shown[0, 3] = 0.0  # a sliver, but triangulated with the other view
    assert placed_on_slivers(placed, points, shown).tolist() == [True, False, False, False, False, False]
    with pytest.raises(ValueError, match="shown"):
        placed_on_slivers(placed, points, shown[:, :5])


def test_a_shoulder_is_behind_the_other_arms_marker_of_its_colour():
    """The pink right shoulder and left elbow, the yellow-green left shoulder and right elbow."""
    from armcap.identity import SHOULDER_BEHIND, shoulders_behind

    rs, ls, re, le = (INDEX[n] for n in ("right_shoulder", "left_shoulder", "right_elbow", "left_elbow"))
    depth = np.full((2, 6), 1.0)
    depth[:, le] = 1.01  # triangulated a little behind the shoulder: the shared blob's pull
    depth[0, re] = 0.9  # well in front of the left shoulder
    depth[1, re] = np.nan  # unknown in camera 1
    out = shoulders_behind(depth, [(re, ls), (rs, le)])
    np.testing.assert_allclose(out[:, rs], 1.01 * (1.0 + SHOULDER_BEHIND))
    np.testing.assert_allclose(out[:, ls], [1.0, 1.0])  # already behind; and as it was where its twin is unknown
    np.testing.assert_allclose(np.delete(out, [rs], axis=1), np.delete(depth, [rs], axis=1))
    assert np.isnan(out[1, re])
    # Two markers of one arm sharing a colour are left as the 3D has them.
    np.testing.assert_allclose(shoulders_behind(depth, [(rs, re)]), depth)
