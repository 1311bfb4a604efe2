"""TAPVid-3D metrics, a drop-in for tapnet's ``tapnet.tapvid3d.evaluation.metrics``.

Replace ``from tapnet.tapvid3d.evaluation import metrics`` by ``from lt3d import tapvid3d as
metrics``: same signature, argument names, defaults, result keys and result shapes; the work is
done by lt3d's C++ kernels (metrics/tapvid3d.h), which match the official code to 1e-6 on the
golden vectors.
"""

from typing import Mapping, Optional

import numpy as np

from . import _lt3d

__all__ = ["compute_tapvid3d_metrics", "PIXEL_TO_FIXED_METRIC_THRESH"]

# The fixed metric thresholds (metres) of use_fixed_metric_threshold, per pixel threshold.
PIXEL_TO_FIXED_METRIC_THRESH = {1: 0.01, 2: 0.04, 4: 0.16, 8: 0.64, 16: 2.56}


def compute_tapvid3d_metrics(
    gt_occluded: np.ndarray,
    gt_tracks: np.ndarray,
    pred_occluded: np.ndarray,
    pred_tracks: np.ndarray,
    intrinsics_params: np.ndarray,
    get_trackwise_metrics: bool = False,
    scaling: str = "median",
    query_points: Optional[np.ndarray] = None,
    use_fixed_metric_threshold: bool = False,
    local_neighborhood_thresh: Optional[float] = 0.05,
    order: str = "n t",
    *,
    threads: int = 0,
) -> Mapping[str, np.ndarray]:
    """TAPVid-3D metrics (3D-AJ, APD, occlusion accuracy) of one video or a batch.

    Args:
      gt_occluded: bool (or 0/1) array [n, t], or as ``order`` says ([t, n], [b, n, t],
        [b, t, n]); True is occluded.
      gt_tracks: [n, t, 3] (same order plus a last axis) x, y, z in each frame's camera frame,
        metres; float32 or float64, any strides.
      pred_occluded: predicted occlusion, like gt_occluded.
      pred_tracks: predicted points, like gt_tracks.
      intrinsics_params: [fx, fy, cx, cy]; batched input may give one row per video, [b, 4].
      get_trackwise_metrics: one value per track ([b, n]) instead of per video ([b]).
      scaling: how the prediction is scaled to the GT: 'median' (default), 'mean', 'none',
        'per_trajectory', 'median_on_queries', 'reproduce_2d' or 'local_neighborhood'.
      query_points: [n, 3] (or [b, n, 3]) t, y, x; needed by 'per_trajectory',
        'median_on_queries' and 'local_neighborhood' (t is rounded, as the reference does).
      use_fixed_metric_threshold: fixed metric thresholds (PIXEL_TO_FIXED_METRIC_THRESH) instead
        of the depth-adaptive ones (thr_px * z_gt / sqrt(fx * fy)).
      local_neighborhood_thresh: neighbourhood radius (metres) of 'local_neighborhood'.
      order: axis order of the inputs: 'n t' (default), 't n', 'b n t' or 'b t n'.
      threads: lt3d only, keyword-only: worker threads for this call (0 = every core).

    Returns:
      A dict, keys in the reference's order: occlusion_accuracy, pts_within_{1,2,4,8,16},
      jaccard_{1,2,4,8,16}, average_jaccard, average_pts_within_thresh; each a float64 array of
      shape [b] ([1] for unbatched input) or [b, n] with get_trackwise_metrics
      ('local_neighborhood' has no batch axis: [] or [n]). A ratio over nothing is NaN.

    Raises:
      ValueError: a wrong rank or shape (the message names the argument, the shape found and
        the one expected), an unknown scaling or order, a missing query_points, a query frame
        outside [0, t), non-positive focal lengths.
      TypeError: coordinates that are not float32/float64, flags that are not bool/int/float.
    """
    return _lt3d._tapvid3d.compute_tapvid3d_metrics(
        gt_occluded, gt_tracks, pred_occluded, pred_tracks, intrinsics_params,
        get_trackwise_metrics, scaling, query_points, use_fixed_metric_threshold,
        local_neighborhood_thresh, order, threads)
