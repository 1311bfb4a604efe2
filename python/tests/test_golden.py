"""The golden metric vectors of shared/data/golden/ through lt3d's Python functions: every
expected value to 1e-6 (null meets NaN), and result keys identical to the official ones, in the
official order.

Why 1e-6 separates right from wrong: every golden value is a ratio of counts over at most a few
hundred points, so the nearest wrong answer (one point more or less in a count) moves a value by
at least 1/(a few hundred) > 1e-3; test_golden_detects_one_flipped_point computes such a wrong
answer and checks that the comparison rejects it."""

import json
import math

import numpy as np
import pytest

import lt3d

TOLERANCE = 1e-6


def load_cases(golden_dir, file_name):
    with open(golden_dir / file_name, encoding="utf-8") as file:
        return json.load(file)["cases"]


def arr(values, dtype=np.float64):
    # Golden inputs use null for NaN.
    return np.array(values, dtype=object).astype(dtype)


def mismatches(expected, actual):
    """Names whose values differ by more than TOLERANCE (None must meet NaN)."""
    bad = []
    for name, want in expected.items():
        got = float(actual[name])
        if want is None:
            if not math.isnan(got):
                bad.append(name)
        elif not abs(got - want) <= TOLERANCE:
            bad.append(name)
    return bad


def run_tapvid2d(case, trackwise):
    inputs = case["inputs"]
    return lt3d.tapvid.compute_tapvid_metrics(
        arr(inputs["query_points"])[None], arr(inputs["gt_occluded"], bool)[None],
        arr(inputs["gt_tracks"])[None], arr(inputs["pred_occluded"], bool)[None],
        arr(inputs["pred_tracks"])[None], case["query_mode"], get_trackwise_metrics=trackwise)


def run_tapvid3d(case, trackwise=False, **changes):
    inputs = dict(case["inputs"], **changes)
    return lt3d.tapvid3d.compute_tapvid3d_metrics(
        arr(inputs["gt_occluded"], bool), arr(inputs["gt_tracks"]),
        arr(inputs["pred_occluded"], bool), arr(inputs["pred_tracks"]),
        arr(inputs["intrinsics_fx_fy_cx_cy"]), get_trackwise_metrics=trackwise,
        scaling=case["scaling"], query_points=arr(inputs["query_points"]),
        use_fixed_metric_threshold=case.get("use_fixed_metric_threshold", False),
        order=case.get("order", "n t"))


def run_reference_kind(case, **changes):
    inputs = dict(case["inputs"], **changes)
    if case["kind"] == "seed3d":
        return lt3d.metrics.seed3d(
            arr(inputs["gt_tracks"]), arr(inputs["pred_tracks"]),
            arr(inputs["gt_occluded"], bool), arr(inputs["pred_occluded"], bool),
            arr(inputs["query_frames"]), valid=arr(inputs["valid"], bool),
            query_mode=case["query_mode"], survival_threshold_m=case["survival_threshold_m"])
    if case["kind"] == "pointodyssey_pips2":
        return lt3d.metrics.pointodyssey_pips2(
            arr(inputs["gt_tracks"]), arr(inputs["pred_tracks"]), arr(inputs["valids"], bool),
            width=case["width"], height=case["height"])
    if case["kind"] == "sceneflow":
        return lt3d.metrics.sceneflow(
            arr(inputs["pc1"]), arr(inputs["sf_gt"]), arr(inputs["sf_pred"]),
            focal=case["focal"], cx=case["cx"], cy=case["cy"])
    raise AssertionError(f"unknown kind {case['kind']}")


OFFICIAL_TAPVID_KEYS = (
    ["occlusion_accuracy"]
    + [f"{name}_{x}" for x in (1, 2, 4, 8, 16) for name in ("pts_within", "jaccard")]
    + ["average_jaccard", "average_pts_within_thresh"])


def test_golden_files_hold_every_kind(golden_dir):
    kinds = [c["kind"] for f in ("tapvid_official.json", "reference_formulas.json")
             for c in load_cases(golden_dir, f)]
    assert {"tapvid2d", "tapvid3d", "seed3d", "pointodyssey_pips2", "sceneflow"} <= set(kinds)


def test_tapvid2d_golden(golden_dir):
    cases = [c for c in load_cases(golden_dir, "tapvid_official.json") if c["kind"] == "tapvid2d"]
    assert cases
    for index, case in enumerate(cases):
        result = run_tapvid2d(case, trackwise=False)
        assert list(result) == list(case["expected"]) == OFFICIAL_TAPVID_KEYS
        n = len(case["inputs"]["gt_tracks"])
        for value in result.values():
            assert value.shape == (1,) and value.dtype == np.float64
        assert mismatches(case["expected"], {k: v[0] for k, v in result.items()}) == [], index
        trackwise = run_tapvid2d(case, trackwise=True)
        assert list(trackwise) == OFFICIAL_TAPVID_KEYS
        assert set(case["expected_trackwise"]) == set(OFFICIAL_TAPVID_KEYS)
        for name, values in case["expected_trackwise"].items():
            assert trackwise[name].shape == (1, n)
            for i, want in enumerate(values):
                assert mismatches({name: want}, {name: trackwise[name][0, i]}) == [], (index, i)


def test_tapvid3d_golden(golden_dir):
    cases = [c for c in load_cases(golden_dir, "tapvid_official.json") if c["kind"] == "tapvid3d"]
    scalings = {c["scaling"] for c in cases}
    assert {"none", "median", "mean", "per_trajectory", "median_on_queries",
            "reproduce_2d"} <= scalings
    for index, case in enumerate(cases):
        result = run_tapvid3d(case)
        assert list(result) == list(case["expected"]) == OFFICIAL_TAPVID_KEYS
        for value in result.values():
            assert value.shape == (1,)
        assert mismatches(case["expected"], {k: v[0] for k, v in result.items()}) == [], index


def test_reference_formula_golden(golden_dir):
    cases = load_cases(golden_dir, "reference_formulas.json")
    assert {c["kind"] for c in cases} == {"seed3d", "pointodyssey_pips2", "sceneflow"}
    for index, case in enumerate(cases):
        result = run_reference_kind(case)
        # Every golden key, plus (seed3d only) lt3d's moving/static split of each delta
        # (docs/metrics.md), which the reference formulas predate.
        extra = set(result) - set(case["expected"])
        assert set(case["expected"]) <= set(result), index
        if case["kind"] == "seed3d":
            assert extra and all(k.startswith("delta") and k.endswith(("_moving", "_static")) for k in extra), index
            assert {k.rsplit("_", 1)[0] for k in extra} <= set(case["expected"]), index
        else:
            assert extra == set(), index
        assert mismatches(case["expected"], result) == [], index


def test_golden_detects_one_flipped_point(golden_dir):
    # The nearest wrong answer: one predicted occlusion flag flipped. It moves the occlusion
    # accuracy by 1/(scored points) > 1e-3, so the 1e-6 comparison must reject it.
    case2d = next(c for c in load_cases(golden_dir, "tapvid_official.json")
                  if c["kind"] == "tapvid2d")
    flipped = [list(row) for row in case2d["inputs"]["pred_occluded"]]
    i, t = next((i, t) for i, row in enumerate(flipped) for t in range(len(row))
                if t > round(case2d["inputs"]["query_points"][i][0]))
    flipped[i][t] = not flipped[i][t]
    wrong = run_tapvid2d(dict(case2d, inputs=dict(case2d["inputs"], pred_occluded=flipped)), False)
    assert "occlusion_accuracy" in mismatches(case2d["expected"], {k: v[0] for k, v in wrong.items()})

    case3d = next(c for c in load_cases(golden_dir, "tapvid_official.json")
                  if c["kind"] == "tapvid3d")
    flipped = [list(row) for row in case3d["inputs"]["pred_occluded"]]
    flipped[0][0] = not flipped[0][0]
    wrong = run_tapvid3d(case3d, pred_occluded=flipped)
    assert "occlusion_accuracy" in mismatches(case3d["expected"], {k: v[0] for k, v in wrong.items()})

    seed = next(c for c in load_cases(golden_dir, "reference_formulas.json")
                if c["kind"] == "seed3d")
    inputs = seed["inputs"]
    flipped = [list(row) for row in inputs["pred_occluded"]]
    i, t = next((i, t) for i, row in enumerate(flipped) for t in range(len(row))
                if t > inputs["query_frames"][i] and inputs["valid"][i][t])
    flipped[i][t] = not flipped[i][t]
    wrong = run_reference_kind(seed, pred_occluded=flipped)
    assert "occlusion_accuracy" in mismatches(seed["expected"], wrong)


def test_tapvid3d_orders_strides_and_batches_agree(golden_dir):
    # The same video given as 't n', as strided views into larger arrays, as a batch of two and
    # in the forms below gives the same numbers bit for bit (copies are made only where needed,
    # the kernels are the same).
    case = next(c for c in load_cases(golden_dir, "tapvid_official.json")
                if c["kind"] == "tapvid3d" and c["scaling"] == "median")
    inputs = case["inputs"]
    gt_occ, pred_occ = arr(inputs["gt_occluded"], bool), arr(inputs["pred_occluded"], bool)
    gt, pred = arr(inputs["gt_tracks"]), arr(inputs["pred_tracks"])
    intr = arr(inputs["intrinsics_fx_fy_cx_cy"])
    base = lt3d.tapvid3d.compute_tapvid3d_metrics(gt_occ, gt, pred_occ, pred, intr)

    transposed = lt3d.tapvid3d.compute_tapvid3d_metrics(
        gt_occ.T, gt.transpose(1, 0, 2), pred_occ.T, pred.transpose(1, 0, 2), intr, order="t n")
    big = np.zeros((gt.shape[0] * 2, gt.shape[1], 5))
    big[::2, :, 1:4] = gt
    big_pred = np.zeros_like(big)
    big_pred[::2, :, 1:4] = pred
    strided = lt3d.tapvid3d.compute_tapvid3d_metrics(
        gt_occ, big[::2, :, 1:4], pred_occ, big_pred[::2, :, 1:4], intr)
    batched = lt3d.tapvid3d.compute_tapvid3d_metrics(
        np.stack([gt_occ, gt_occ]), np.stack([gt, gt]), np.stack([pred_occ, pred_occ]),
        np.stack([pred, pred]), np.stack([intr, intr]), order="b n t")
    # ndarray subclasses (read through numpy.asarray), read-only arrays (read in place) and
    # integer flags (compared with 0) as well.
    class Subclass(np.ndarray):
        pass

    subclassed = lt3d.tapvid3d.compute_tapvid3d_metrics(
        *(a.view(Subclass) for a in (gt_occ, gt, pred_occ, pred)), intr.view(Subclass))
    frozen_inputs = [a.copy() for a in (gt_occ, gt, pred_occ, pred)]
    for a in frozen_inputs:
        a.flags.writeable = False
    frozen = lt3d.tapvid3d.compute_tapvid3d_metrics(*frozen_inputs, intr)
    int_flags = lt3d.tapvid3d.compute_tapvid3d_metrics(
        gt_occ.astype(np.int8), gt, pred_occ.astype(np.int8), pred, intr)
    for name, value in base.items():
        assert transposed[name].tobytes() == value.tobytes(), name
        assert strided[name].tobytes() == value.tobytes(), name
        assert batched[name].shape == (2,)
        assert batched[name].tobytes() == np.repeat(value, 2).tobytes(), name
        for other in (subclassed, frozen, int_flags):
            assert other[name].tobytes() == value.tobytes(), name
    assert mismatches(case["expected"], {k: v[0] for k, v in base.items()}) == []


def test_tapvid3d_float32_matches_float64(golden_dir):
    # float32 inputs run the float32 kernels: the thresholds compare squared distances of points
    # that lie 1e-7 relative from their float64 values, so on these random golden points every
    # count, and so every value, is the same as with float64.
    case = next(c for c in load_cases(golden_dir, "tapvid_official.json")
                if c["kind"] == "tapvid3d" and c["scaling"] == "none")
    inputs = case["inputs"]
    as32 = lt3d.tapvid3d.compute_tapvid3d_metrics(
        arr(inputs["gt_occluded"], bool), arr(inputs["gt_tracks"], np.float32),
        arr(inputs["pred_occluded"], bool), arr(inputs["pred_tracks"], np.float32),
        arr(inputs["intrinsics_fx_fy_cx_cy"]), scaling="none")
    assert mismatches(case["expected"], {k: v[0] for k, v in as32.items()}) == []


def test_tapvid3d_trackwise_sums_to_the_video(golden_dir):
    # Trackwise values are per track ([1, n]); a track's jaccard uses its own counts only, so
    # with scaling 'none' the video's occlusion accuracy is the mean of the per-track ones
    # weighted by the frames (all tracks have t frames here: the plain mean).
    case = next(c for c in load_cases(golden_dir, "tapvid_official.json")
                if c["kind"] == "tapvid3d" and c["scaling"] == "none")
    result = run_tapvid3d(case, trackwise=True)
    n = len(case["inputs"]["gt_tracks"])
    assert result["occlusion_accuracy"].shape == (1, n)
    assert abs(result["occlusion_accuracy"].mean() - case["expected"]["occlusion_accuracy"]) < 1e-12


def test_local_neighborhood_shapes_and_sum(golden_dir):
    # 'local_neighborhood' has no batch axis (the reference's output order is 'n t'): a scalar
    # per video and (n,) per track. With a radius smaller than any distance between two GT
    # points each track is its own only neighbour, weighted #visible / max(1, #visible) = 1 where
    # it has a visible frame, so the result equals 'per_trajectory' scaling.
    case = next(c for c in load_cases(golden_dir, "tapvid_official.json")
                if c["kind"] == "tapvid3d" and c["scaling"] == "per_trajectory")
    inputs = case["inputs"]
    args = (arr(inputs["gt_occluded"], bool), arr(inputs["gt_tracks"]),
            arr(inputs["pred_occluded"], bool), arr(inputs["pred_tracks"]),
            arr(inputs["intrinsics_fx_fy_cx_cy"]))
    queries = arr(inputs["query_points"])
    assert not args[0].all(axis=1).any()  # no track occluded in every frame (weight 0)
    video = lt3d.tapvid3d.compute_tapvid3d_metrics(
        *args, scaling="local_neighborhood", query_points=queries, local_neighborhood_thresh=1e-9)
    tracks = lt3d.tapvid3d.compute_tapvid3d_metrics(
        *args, get_trackwise_metrics=True, scaling="local_neighborhood", query_points=queries,
        local_neighborhood_thresh=1e-9)
    per_traj = lt3d.tapvid3d.compute_tapvid3d_metrics(
        *args, scaling="per_trajectory", query_points=queries)
    n = len(inputs["gt_tracks"])
    assert video["average_jaccard"].shape == ()
    assert tracks["average_jaccard"].shape == (n,)
    assert mismatches(case["expected"], {k: float(v) for k, v in video.items()}) == []
    assert mismatches({k: float(v[0]) for k, v in per_traj.items()},
                      {k: float(v) for k, v in video.items()}) == []
