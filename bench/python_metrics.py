#!/usr/bin/env python3
"""Throughput of lt3d's Python metrics against a plain numpy implementation of the same formulas
(spec/metrics.md sections 2 and 3), in the same process, on one thread.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_metrics.py [--tracks 1024] [--frames 300]

Prints, for TAPVid-3D (median scaling) and TAP-Vid 2D ('first' queries), the median time of
each implementation and the median of the per-round speed-ups over --repeats rounds, each round
one call of each side back to back (so that load from other processes hits both alike), timed
as this thread's CPU time; checks
first that both give the same numbers (to 1e-9). Target (issue 16): >= 40x for TAPVid-3D with median scaling, one thread.
The numpy side runs single-threaded too when numpy's BLAS honours OMP/OPENBLAS_NUM_THREADS
(the formulas use no BLAS call anyway).
"""

import argparse
import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402  (after the thread limits)

import lt3d  # noqa: E402

THRESHOLDS = (1, 2, 4, 8, 16)


def numpy_counts_to_metrics(evaluated, correct_occ, visible, within, tp, fp):
    out = {"occlusion_accuracy": correct_occ / evaluated}
    frac, jac = [], []
    for k, x in enumerate(THRESHOLDS):
        out[f"pts_within_{x}"] = within[k] / visible
        out[f"jaccard_{x}"] = tp[k] / (visible + fp[k])
        frac.append(out[f"pts_within_{x}"])
        jac.append(out[f"jaccard_{x}"])
    out["average_jaccard"] = np.mean(jac, axis=0)
    out["average_pts_within_thresh"] = np.mean(frac, axis=0)
    return out


def numpy_tapvid3d_median(gt_occ, gt, pred_occ, pred, intrinsics):
    """TAPVid-3D, one video [n, t], median scaling, depth-adaptive thresholds."""
    both_visible = ~gt_occ & ~pred_occ
    gt_norm = np.sqrt(np.maximum(1e-12, (gt ** 2).sum(-1)))[both_visible]
    pred_norm = np.sqrt(np.maximum(1e-12, (pred ** 2).sum(-1)))[both_visible]
    scaled = pred * (np.nanmedian(gt_norm) / np.nanmedian(pred_norm))
    dist2 = ((scaled - gt) ** 2).sum(-1)
    per_px = gt[..., 2] / np.sqrt(intrinsics[0] * intrinsics[1])
    visible, pred_visible = ~gt_occ, ~pred_occ
    within, tp, fp = [], [], []
    for x in THRESHOLDS:
        close = dist2 < (x * per_px) ** 2
        within.append(np.sum(close & visible))
        tp.append(np.sum(close & visible & pred_visible))
        fp.append(np.sum(pred_visible & ~(visible & close)))
    return numpy_counts_to_metrics(gt_occ.size, np.sum(gt_occ == pred_occ), np.sum(visible),
                                   within, tp, fp)


def numpy_tapvid2d_first(query_frame, gt_occ, gt, pred_occ, pred):
    """TAP-Vid 2D, one video [n, t], 'first' queries (frames after the query)."""
    t = gt_occ.shape[1]
    mask = np.arange(t)[None, :] > query_frame[:, None]
    dist2 = ((pred - gt) ** 2).sum(-1)
    visible, pred_visible = ~gt_occ, ~pred_occ
    within, tp, fp = [], [], []
    for x in THRESHOLDS:
        close = dist2 < x * x
        within.append(np.sum(close & visible & mask))
        tp.append(np.sum(close & visible & pred_visible & mask))
        fp.append(np.sum(pred_visible & ~(visible & close) & mask))
    return numpy_counts_to_metrics(np.sum(mask), np.sum((gt_occ == pred_occ) & mask),
                                   np.sum(visible & mask), within, tp, fp)


def seconds(fn):
    # CPU time of this thread, where both sides run (lt3d's one-thread arena runs its work on the
    # calling thread): on a shared machine, time spent preempted is not counted.
    start = time.thread_time()
    fn()
    return time.thread_time() - start


def alternating_rounds(fast, slow, repeats):
    """(median fast time, median slow time, median of the per-round slow / fast ratios)."""
    fast_times, slow_times, ratios = [], [], []
    for _ in range(repeats):
        a, b = seconds(fast), seconds(slow)
        fast_times.append(a)
        slow_times.append(b)
        ratios.append(b / a)
    return statistics.median(fast_times), statistics.median(slow_times), statistics.median(ratios)


def check_same(name, lt3d_result, numpy_result):
    for key, value in numpy_result.items():
        got = float(np.asarray(lt3d_result[key]).ravel()[0])
        if not abs(got - float(value)) <= 1e-9:
            raise SystemExit(f"{name}: {key} differs: lt3d {got}, numpy {float(value)}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--tracks", type=int, default=1024)
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    n, t = args.tracks, args.frames

    gt = rng.uniform(-2, 2, (n, t, 3)) + np.array([0, 0, 6.0])
    pred = 1.3 * (gt + rng.normal(0, 0.05, gt.shape))  # off in scale, which median scaling undoes
    gt_occ = rng.random((n, t)) < 0.2
    pred_occ = gt_occ ^ (rng.random((n, t)) < 0.1)
    intrinsics = np.array([500.0, 500.0, 320.0, 240.0])

    def run_lt3d_3d():
        return lt3d.tapvid3d.compute_tapvid3d_metrics(gt_occ, gt, pred_occ, pred, intrinsics,
                                                      scaling="median", threads=1)

    def run_numpy_3d():
        return numpy_tapvid3d_median(gt_occ, gt, pred_occ, pred, intrinsics)

    check_same("tapvid3d", run_lt3d_3d(), run_numpy_3d())
    result_3d = alternating_rounds(run_lt3d_3d, run_numpy_3d, args.repeats)

    gt2 = rng.uniform(0, 256, (n, t, 2))
    pred2 = gt2 + rng.normal(0, 3, gt2.shape)
    query_frame = rng.integers(0, t, n)
    queries = np.stack([query_frame, gt2[np.arange(n), query_frame, 1],
                        gt2[np.arange(n), query_frame, 0]], axis=-1).astype(np.float64)

    def run_lt3d_2d():
        return lt3d.tapvid.compute_tapvid_metrics(queries[None], gt_occ[None], gt2[None],
                                                  pred_occ[None], pred2[None], "first",
                                                  threads=1)

    def run_numpy_2d():
        return numpy_tapvid2d_first(query_frame, gt_occ, gt2, pred_occ, pred2)

    check_same("tapvid2d", run_lt3d_2d(), run_numpy_2d())
    result_2d = alternating_rounds(run_lt3d_2d, run_numpy_2d, args.repeats)

    print(f"{n} tracks x {t} frames, float64, one thread, medians of {args.repeats} rounds")
    print(f"{'metric':<28} {'lt3d ms':>9} {'numpy ms':>9} {'speed-up':>9}")
    for name, (a, b, ratio) in (("tapvid3d (median scaling)", result_3d),
                                ("tapvid2d (first)", result_2d)):
        print(f"{name:<28} {a * 1e3:9.2f} {b * 1e3:9.2f} {ratio:8.1f}x")
    target = result_3d[2] >= 40
    print(f"target >= 40x for tapvid3d median: {'met' if target else 'NOT met'}")


if __name__ == "__main__":
    main()
