"""TAP-Vid 2D metrics, a drop-in for tapnet's ``evaluation_datasets.compute_tapvid_metrics``.

Replace ``from tapnet import evaluation_datasets`` by ``from lt3d import tapvid as
evaluation_datasets``: same signature, argument names, result keys and shapes, computed by
lt3d's C++ kernels (metrics/tapvid.h).
"""

from typing import Mapping

import numpy as np

from . import _lt3d

__all__ = ["compute_tapvid_metrics"]


def compute_tapvid_metrics(
    query_points: np.ndarray,
    gt_occluded: np.ndarray,
    gt_tracks: np.ndarray,
    pred_occluded: np.ndarray,
    pred_tracks: np.ndarray,
    query_mode: str,
    get_trackwise_metrics: bool = False,
    *,
    threads: int = 0,
) -> Mapping[str, np.ndarray]:
    """TAP-Vid metrics (Jaccard, points within threshold, occlusion accuracy) of a batch.

    Args:
      query_points: [b, n, 3] t, y, x (t is rounded to the query frame).
      gt_occluded: bool (or 0/1) [b, n, t]; True is occluded.
      gt_tracks: [b, n, t, 2] x, y in pixels of a 256x256 frame; float32 or float64, any strides.
      pred_occluded: predicted occlusion, like gt_occluded.
      pred_tracks: predicted points, like gt_tracks.
      query_mode: 'first' (frames after the query count) or 'strided' (every frame but the query).
      get_trackwise_metrics: one value per track ([b, n]) instead of per video ([b]).
      threads: lt3d only, keyword-only: worker threads for this call (0 = every core).

    Returns:
      A dict, keys in the reference's order: occlusion_accuracy, pts_within_{1,2,4,8,16},
      jaccard_{1,2,4,8,16}, average_jaccard, average_pts_within_thresh; float64 arrays of shape
      [b] or [b, n]. A ratio over nothing is NaN.

    Raises:
      ValueError: a wrong rank or shape (naming the argument, the shape found and expected), an
        unknown query_mode, a query frame outside [0, t).
      TypeError: coordinates that are not float32/float64, flags that are not bool/int/float.
    """
    return _lt3d._tapvid.compute_tapvid_metrics(
        query_points, gt_occluded, gt_tracks, pred_occluded, pred_tracks, query_mode,
        get_trackwise_metrics, threads)
