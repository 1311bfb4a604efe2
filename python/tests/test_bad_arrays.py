"""Bad arguments raise ValueError or TypeError naming the argument, the shape (or dtype) found and
the one expected; degenerate but well-formed inputs (no tracks, NaN predictions) return NaN
metrics. None of them may crash the interpreter, which would fail the whole run."""

import re

import numpy as np
import pytest

import lt3d

N, T = 6, 5
RNG = np.random.default_rng(0)


def tapvid3d_args(n=N, t=T):
    gt = RNG.uniform(-1, 1, (n, t, 3)) + [0, 0, 3]
    return dict(gt_occluded=RNG.random((n, t)) < 0.3, gt_tracks=gt,
                pred_occluded=RNG.random((n, t)) < 0.3, pred_tracks=gt + 0.01,
                intrinsics_params=np.array([100.0, 100.0, 64.0, 64.0]))


def tapvid2d_args(b=1, n=N, t=T):
    gt = RNG.uniform(0, 256, (b, n, t, 2))
    queries = np.zeros((b, n, 3))
    return dict(query_points=queries, gt_occluded=np.zeros((b, n, t), bool), gt_tracks=gt,
                pred_occluded=np.zeros((b, n, t), bool), pred_tracks=gt + 1.5,
                query_mode="first")


def seed3d_args(n=N, t=T):
    gt = RNG.uniform(-1, 1, (n, t, 3))
    return dict(gt_tracks=gt, pred_tracks=gt + 0.01, gt_occluded=np.zeros((n, t), bool),
                pred_occluded=np.zeros((n, t), bool), query_frames=np.zeros(n, np.int64))


def expect(error, call, *fragments):
    with pytest.raises(error) as info:
        call()
    message = str(info.value)
    for fragment in fragments:
        assert fragment in message, message
    return message


def test_sanity_of_the_fixtures():
    # The well-formed arguments of the cases below run (so each case fails for its one change).
    assert lt3d.tapvid3d.compute_tapvid3d_metrics(**tapvid3d_args())["average_jaccard"].shape == (1,)
    assert lt3d.tapvid.compute_tapvid_metrics(**tapvid2d_args())["average_jaccard"].shape == (1,)
    # Errors of 0.01 * sqrt(3) = 1.7 cm: within 2, 4, 8, 16 cm and not 1 cm, so 4/5.
    assert lt3d.metrics.seed3d(**seed3d_args())["delta_avg"] == pytest.approx(0.8, abs=1e-12)


def test_wrong_rank_names_argument_and_shapes():
    args = tapvid3d_args()
    args["pred_tracks"] = args["pred_tracks"][..., :2]
    expect(ValueError, lambda: lt3d.tapvid3d.compute_tapvid3d_metrics(**args),
           "pred_tracks", "(6, 5, 2) found", "expected (n, t, 3) = (6, 5, 3)")
    args = tapvid3d_args()
    args["gt_tracks"] = args["gt_tracks"][0]
    expect(ValueError, lambda: lt3d.tapvid3d.compute_tapvid3d_metrics(**args),
           "gt_tracks", "(5, 3) found", "expected (n, t, 3) = (6, 5, 3)")
    # Unbatched input to the 2D evaluator, which takes batches only.
    args = tapvid2d_args()
    args["gt_tracks"] = args["gt_tracks"][0]
    expect(ValueError, lambda: lt3d.tapvid.compute_tapvid_metrics(**args),
           "gt_tracks", "(6, 5, 2) found", "expected (b, n, t, 2) = (1, 6, 5, 2)")


def test_wrong_length_names_argument_and_shapes():
    args = tapvid3d_args()
    args["pred_occluded"] = args["pred_occluded"][:, :4]
    expect(ValueError, lambda: lt3d.tapvid3d.compute_tapvid3d_metrics(**args),
           "pred_occluded", "(6, 4) found", "expected (n, t) = (6, 5)")
    args = tapvid3d_args()
    as_int = dict(args, intrinsics_params=np.array([100, 100, 64, 64]))  # integers are exact
    assert lt3d.tapvid3d.compute_tapvid3d_metrics(**as_int)["average_jaccard"].tobytes() == \
        lt3d.tapvid3d.compute_tapvid3d_metrics(**args)["average_jaccard"].tobytes()
    args["intrinsics_params"] = np.array([100.0, 100.0, 64.0])
    expect(ValueError, lambda: lt3d.tapvid3d.compute_tapvid3d_metrics(**args),
           "intrinsics_params", "(3,) found", "expected (4,)")
    args = seed3d_args()
    args["query_frames"] = np.zeros(N + 1)
    expect(ValueError, lambda: lt3d.metrics.seed3d(**args),
           "query_frames", "(7,) found", "expected (n,) = (6,)")
    expect(ValueError, lambda: lt3d.metrics.sceneflow(np.zeros((4, 3)), np.zeros((4, 3)),
                                                      np.zeros((5, 3))),
           "sf_pred", "(5, 3) found", "expected (n, 3) = (4, 3)")
    expect(ValueError, lambda: lt3d.metrics.pointodyssey_pips2(
        np.zeros((4, 3, 2)), np.zeros((4, 3, 2)), np.ones((3, 4), bool)),
        "valids", "(3, 4) found", "expected (s, n) = (4, 3)")


def test_wrong_dtype_raises_type_error():
    args = tapvid3d_args()
    args["gt_tracks"] = args["gt_tracks"].astype(np.int32)
    expect(TypeError, lambda: lt3d.tapvid3d.compute_tapvid3d_metrics(**args),
           "gt_tracks", "int32", "float32 or float64")
    args = tapvid3d_args()
    args["pred_tracks"] = args["pred_tracks"].astype(np.float16)
    expect(TypeError, lambda: lt3d.tapvid3d.compute_tapvid3d_metrics(**args),
           "pred_tracks", "float16")
    args = tapvid2d_args()
    args["gt_occluded"] = np.full(args["gt_occluded"].shape, "x")
    expect(TypeError, lambda: lt3d.tapvid.compute_tapvid_metrics(**args), "gt_occluded", "<U1")
    args = seed3d_args()
    args["query_frames"] = np.array([object()] * N)
    expect(TypeError, lambda: lt3d.metrics.seed3d(**args), "query_frames", "object")
    args = tapvid3d_args()
    args["gt_tracks"] = None
    expect(TypeError, lambda: lt3d.tapvid3d.compute_tapvid3d_metrics(**args), "gt_tracks", "None")
    args = tapvid3d_args()
    args["gt_tracks"] = [[1.0, 2.0], [3.0]]  # ragged: not an array at all
    with pytest.raises((TypeError, ValueError)):
        lt3d.tapvid3d.compute_tapvid3d_metrics(**args)


def test_bad_values_raise_value_error():
    args = tapvid2d_args()
    args["query_points"] = args["query_points"].copy()
    args["query_points"][0, 2, 0] = T  # one past the last frame
    expect(ValueError, lambda: lt3d.tapvid.compute_tapvid_metrics(**args),
           "query_points", "outside [0, 5)")
    args = tapvid2d_args()
    args["query_mode"] = "last"
    expect(ValueError, lambda: lt3d.tapvid.compute_tapvid_metrics(**args), "last")
    expect(ValueError, lambda: lt3d.tapvid3d.compute_tapvid3d_metrics(**tapvid3d_args(),
                                                                      scaling="per_trajectory"),
           "query_points", "per_trajectory")
    expect(ValueError, lambda: lt3d.tapvid3d.compute_tapvid3d_metrics(**tapvid3d_args(),
                                                                      scaling="huge"), "huge")
    expect(ValueError, lambda: lt3d.tapvid3d.compute_tapvid3d_metrics(**tapvid3d_args(),
                                                                      order="n x"), "order")
    args = tapvid3d_args()
    args["intrinsics_params"] = np.array([0.0, 100.0, 64.0, 64.0])
    expect(ValueError, lambda: lt3d.tapvid3d.compute_tapvid3d_metrics(**args), "focal")
    # The same error raised inside a one-thread arena, without the GIL, reaches Python too.
    expect(ValueError, lambda: lt3d.tapvid3d.compute_tapvid3d_metrics(**args, threads=1), "focal")
    expect(ValueError, lambda: lt3d.tapvid3d.compute_tapvid3d_metrics(**tapvid3d_args(),
                                                                      threads=-1), "threads")
    # A thread count far above the cores is clamped (an arena that size crashed the interpreter).
    huge = lt3d.tapvid3d.compute_tapvid3d_metrics(**tapvid3d_args(), threads=10**6)
    assert huge["average_jaccard"].shape == (1,)
    expect(TypeError, lambda: lt3d.tapvid3d.compute_tapvid3d_metrics(
        **tapvid3d_args(), scaling="local_neighborhood", query_points=np.zeros((N, 3)),
        local_neighborhood_thresh="x"), "local_neighborhood_thresh", "'x'")
    expect(TypeError, lambda: lt3d.write_synth("kubric", 1, "hdf5", "/nonexistent/x",
                                               num_frames="many"))
    expect(ValueError, lambda: lt3d.metrics.seed3d(**seed3d_args(), survival_threshold_m=-1.0),
           "survival")
    expect(ValueError, lambda: lt3d.metrics.pointodyssey_pips2(
        np.zeros((4, 3, 2)), np.zeros((4, 3, 2)), np.ones((4, 3), bool), width=0), "image size 0x540")


def test_degenerate_inputs_give_nan_not_a_crash():
    # No tracks: every ratio is over nothing.
    empty = lt3d.tapvid3d.compute_tapvid3d_metrics(**tapvid3d_args(n=0))
    assert np.isnan(empty["average_jaccard"]).all() and empty["average_jaccard"].shape == (1,)
    empty2d = lt3d.tapvid.compute_tapvid_metrics(**tapvid2d_args(b=0))
    assert empty2d["average_jaccard"].shape == (0,)
    assert np.isnan(lt3d.metrics.seed3d(**seed3d_args(n=0))["delta_avg"])
    # NaN predictions are misses (the median scale skips them), never a crash.
    args = tapvid3d_args()
    args["pred_tracks"] = np.full_like(args["pred_tracks"], np.nan)
    result = lt3d.tapvid3d.compute_tapvid3d_metrics(**args)
    assert not (result["pts_within_16"] > 0).any()
    args = seed3d_args()
    args["pred_tracks"] = np.full_like(args["pred_tracks"], np.nan)
    assert lt3d.metrics.seed3d(**args)["delta_16cm"] == 0.0


def test_strided_and_float32_arguments_are_accepted():
    args = tapvid3d_args()
    base = lt3d.tapvid3d.compute_tapvid3d_metrics(**args)
    reversed_frames = dict(args)
    for key in ("gt_occluded", "gt_tracks", "pred_occluded", "pred_tracks"):
        reversed_frames[key] = args[key][:, ::-1][:, ::-1]  # a negative-stride view of a view
    again = lt3d.tapvid3d.compute_tapvid3d_metrics(**reversed_frames)
    for name, value in base.items():
        assert again[name].tobytes() == value.tobytes()
    occ_as_int = dict(args, gt_occluded=args["gt_occluded"].astype(np.int64),
                      pred_occluded=args["pred_occluded"].astype(np.float32))
    ints = lt3d.tapvid3d.compute_tapvid3d_metrics(**occ_as_int)
    for name, value in base.items():
        assert ints[name].tobytes() == value.tobytes()


def test_lists_are_read_as_arrays():
    args = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in tapvid2d_args().items()}
    result = lt3d.tapvid.compute_tapvid_metrics(**args)
    # Every error is 1.5 * sqrt(2) = 2.12 px: within 4 px, not within 2 px.
    assert result["pts_within_2"][0] == 0.0
    assert result["pts_within_4"][0] == 1.0
