"""The drop-in promise: lt3d's evaluators have the official ones' parameters, in order, with the
same defaults (tapnet commit c2cbab81, whose outputs the golden vectors hold), plus lt3d's
keyword-only `threads`; and a TAP-Vid 2D .npz written with numpy opens with the documented
pixel conversion (u = x * W - 0.5)."""

import inspect

import numpy as np

import lt3d

NO_DEFAULT = inspect.Parameter.empty

# tapnet tapvid3d/evaluation/metrics.py compute_tapvid3d_metrics.
OFFICIAL_TAPVID3D = [
    ("gt_occluded", NO_DEFAULT), ("gt_tracks", NO_DEFAULT), ("pred_occluded", NO_DEFAULT),
    ("pred_tracks", NO_DEFAULT), ("intrinsics_params", NO_DEFAULT),
    ("get_trackwise_metrics", False), ("scaling", "median"), ("query_points", None),
    ("use_fixed_metric_threshold", False), ("local_neighborhood_thresh", 0.05), ("order", "n t"),
]
# tapnet evaluation_datasets.py compute_tapvid_metrics.
OFFICIAL_TAPVID = [
    ("query_points", NO_DEFAULT), ("gt_occluded", NO_DEFAULT), ("gt_tracks", NO_DEFAULT),
    ("pred_occluded", NO_DEFAULT), ("pred_tracks", NO_DEFAULT), ("query_mode", NO_DEFAULT),
    ("get_trackwise_metrics", False),
]


def positional(fn):
    params = inspect.signature(fn).parameters.values()
    return [(p.name, p.default) for p in params if p.kind is p.POSITIONAL_OR_KEYWORD]


def test_signatures_match_the_official_evaluators():
    assert positional(lt3d.tapvid3d.compute_tapvid3d_metrics) == OFFICIAL_TAPVID3D
    assert positional(lt3d.tapvid.compute_tapvid_metrics) == OFFICIAL_TAPVID
    for fn in (lt3d.tapvid3d.compute_tapvid3d_metrics, lt3d.tapvid.compute_tapvid_metrics):
        threads = inspect.signature(fn).parameters["threads"]
        assert threads.kind is threads.KEYWORD_ONLY and threads.default == 0
        assert "Returns" in fn.__doc__ and "ValueError" in fn.__doc__
    assert lt3d.tapvid3d.PIXEL_TO_FIXED_METRIC_THRESH == {1: 0.01, 2: 0.04, 4: 0.16, 8: 0.64,
                                                          16: 2.56}


def test_tapvid2d_npz_opens_with_pixel_conversion(tmp_path):
    rng = np.random.default_rng(3)
    t, h, w, n = 4, 24, 32, 5
    video = rng.integers(0, 256, (t, h, w, 3), dtype=np.uint8)
    points = rng.uniform(0.1, 0.9, (n, t, 2))
    occluded = rng.random((n, t)) < 0.3
    occluded[:, 0] = False  # every track visible at its first frame, its query
    path = tmp_path / "clip.npz"
    np.savez(path, video=video, points=points, occluded=occluded)
    seq = lt3d.open(f"tapvid2d:{path}")
    assert (len(seq), seq.width, seq.height, seq.source_format) == (t, w, h, "tapvid2d")
    assert (seq.rgb(2) == video[2]).all()
    tracks = seq.tracks
    expected_uv = points * np.array([w, h]) - 0.5
    assert np.allclose(tracks.uv, expected_uv, atol=1e-4)
    # The raster convention without the half-pixel shift is the nearest wrong answer: 0.5 px off.
    assert not np.allclose(tracks.uv, points * np.array([w, h]), atol=0.25)
    assert (tracks.occluded == occluded).all()
    assert (tracks.query_frame == 0).all()
