"""The seed paper's 3D metrics, PointOdyssey's pips2 protocol and scene flow (spec/metrics.md
sections 1, 4 and 5), with the argument and result names of the golden vectors' references.
Each returns a dict of floats; a ratio over nothing is NaN."""

from typing import Dict, Optional

import numpy as np

from . import _lt3d

__all__ = ["seed3d", "pointodyssey_pips2", "sceneflow"]


def seed3d(
    gt_tracks: np.ndarray,
    pred_tracks: np.ndarray,
    gt_occluded: np.ndarray,
    pred_occluded: np.ndarray,
    query_frames: np.ndarray,
    valid: Optional[np.ndarray] = None,
    query_mode: str = "first",
    survival_threshold_m: float = 0.5,
    *,
    threads: int = 0,
) -> Dict[str, float]:
    """The seed paper's 3D metrics of one video.

    Args:
      gt_tracks, pred_tracks: [n, t, 3] metres, in one frame shared by both (float32/float64).
      gt_occluded, pred_occluded: [n, t] bool (True = occluded).
      query_frames: [n] each track's query frame, in [0, t).
      valid: [n, t] bool where the GT is defined; None = everywhere.
      query_mode: 'first' (frames after the query) or 'strided' (every frame but the query).
      survival_threshold_m: a survival walk ends at its first error above this.
      threads: worker threads for this call (0 = every core).

    Returns:
      occlusion_accuracy, delta_{1,2,4,8,16}cm, delta_occluded_{1,2,4,8,16}cm, delta_avg,
      delta_avg_occluded, survival_rate.
    """
    return _lt3d._metrics.seed3d(gt_tracks, pred_tracks, gt_occluded, pred_occluded,
                                 query_frames, valid, query_mode, survival_threshold_m, threads)


def pointodyssey_pips2(
    gt_tracks: np.ndarray,
    pred_tracks: np.ndarray,
    valids: np.ndarray,
    width: int = 960,
    height: int = 540,
    survival_threshold_px: float = 16.0,
) -> Dict[str, float]:
    """PointOdyssey's 2D protocol (pips2 test_on_pod.py) of one video; frame 0 is every query.

    Args:
      gt_tracks, pred_tracks: [s, n, 2] x, y pixels of a width x height frame, frame-major as
        pips2 holds them (float32/float64).
      valids: [s, n] bool.
      width, height: the frame size (errors are measured in 256x256 units).
      survival_threshold_px: a track stops surviving above this error (256x256 px).

    Returns:
      d_{1,2,4,8,16}, d_avg, survival (percent) and median_l2.
    """
    return _lt3d._metrics.pointodyssey_pips2(gt_tracks, pred_tracks, valids, width, height,
                                             survival_threshold_px)


def sceneflow(
    pc1: np.ndarray,
    sf_gt: np.ndarray,
    sf_pred: np.ndarray,
    focal: float = 1050.0,
    cx: float = 479.5,
    cy: float = 269.5,
) -> Dict[str, float]:
    """Scene-flow metrics of one sample (PointPWC / HPLFlowNet evaluation_utils.py).

    Args:
      pc1: [n, 3] the first cloud as PointPWC loads it (x and z flipped), metres.
      sf_gt, sf_pred: [n, 3] GT and predicted flow of pc1.
      focal, cx, cy: the camera of the 2D metrics (f = -focal on the flipped clouds).

    Returns:
      EPE3D, Acc3DS, Acc3DR, Outliers3D, EPE2D, Acc2D.
    """
    return _lt3d._metrics.sceneflow(pc1, sf_gt, sf_pred, focal, cx, cy)
