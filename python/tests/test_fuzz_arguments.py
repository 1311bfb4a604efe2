"""Seeded random mutations of well-formed arguments of every metric function (wrong ranks, axes
of length 0 or off by one, other dtypes, None, NaN and infinite values, non-contiguous views,
scalars, lists) must each return a result or raise ValueError / TypeError / IndexError, never
crash. The calls run in a child interpreter so that a crash fails this test with the seed and
the case, instead of ending the whole pytest run."""

import subprocess
import sys
import textwrap

CHILD = textwrap.dedent('''
    import sys
    import numpy as np
    import lt3d

    rng = np.random.default_rng(int(sys.argv[1]))
    N, T = 5, 4

    def base(name):
        gt3, gt2 = rng.uniform(1, 3, (N, T, 3)), rng.uniform(0, 256, (1, N, T, 2))
        occ = rng.random((N, T)) < 0.3
        if name == "tapvid3d":
            return lt3d.tapvid3d.compute_tapvid3d_metrics, dict(
                gt_occluded=occ, gt_tracks=gt3, pred_occluded=~occ, pred_tracks=gt3 * 1.1,
                intrinsics_params=np.array([50.0, 50.0, 8.0, 8.0]),
                scaling=str(rng.choice(["median", "mean", "none", "per_trajectory",
                                        "median_on_queries", "reproduce_2d",
                                        "local_neighborhood"])),
                query_points=np.zeros((N, 3)), get_trackwise_metrics=bool(rng.integers(2)))
        if name == "tapvid":
            return lt3d.tapvid.compute_tapvid_metrics, dict(
                query_points=np.zeros((1, N, 3)), gt_occluded=occ[None], gt_tracks=gt2,
                pred_occluded=occ[None], pred_tracks=gt2 + 1, query_mode="strided",
                get_trackwise_metrics=bool(rng.integers(2)))
        if name == "seed3d":
            return lt3d.metrics.seed3d, dict(
                gt_tracks=gt3, pred_tracks=gt3 + 0.01, gt_occluded=occ, pred_occluded=occ,
                query_frames=np.zeros(N), valid=~occ, query_mode="strided")
        if name == "pips2":
            return lt3d.metrics.pointodyssey_pips2, dict(
                gt_tracks=gt3[..., :2].transpose(1, 0, 2), pred_tracks=gt3[..., :2].transpose(1, 0, 2),
                valids=~occ.T)
        return lt3d.metrics.sceneflow, dict(pc1=gt3[0], sf_gt=gt3[1], sf_pred=gt3[2])

    def mutate(value):
        if not isinstance(value, np.ndarray):
            return value
        kind = rng.integers(11)
        if kind == 0:
            return None
        if kind == 1:
            return value[..., None]
        if kind == 2 and value.ndim > 0:
            return value[0]
        if kind == 3 and value.ndim > 0:
            return np.take(value, [], axis=int(rng.integers(value.ndim)))
        if kind == 4 and value.ndim > 0:
            axis = int(rng.integers(value.ndim))
            return np.concatenate([value, np.take(value, [0], axis=axis)], axis=axis)
        if kind == 5:
            return value.astype(rng.choice([np.int8, np.float16, np.complex64, np.uint64, object]))
        if kind == 6 and value.dtype.kind == "f":
            out = value.copy()
            out.flat[rng.integers(out.size)] = rng.choice([np.nan, np.inf, -np.inf, 1e300])
            return out
        if kind == 7:
            return np.repeat(value, 2, axis=-1)[..., ::2] if value.ndim else value
        if kind == 8:
            return value.tolist()
        if kind == 9:
            return float(rng.normal())
        return value

    for case in range(int(sys.argv[2])):
        name = rng.choice(["tapvid3d", "tapvid", "seed3d", "pips2", "sceneflow"])
        fn, kwargs = base(name)
        for key in rng.choice(list(kwargs), size=int(rng.integers(1, 3)), replace=False):
            kwargs[key] = mutate(kwargs[key])
        print(case, name, flush=True)
        try:
            fn(**kwargs)
        except (ValueError, TypeError, IndexError):
            pass
    print("survived", flush=True)
''')


def test_random_bad_arguments_never_crash():
    for seed in (1, 2):
        child = subprocess.run([sys.executable, "-c", CHILD, str(seed), "200"],
                               capture_output=True, text=True, timeout=300)
        last = child.stdout.strip().splitlines()[-1:] or ["(no output)"]
        assert child.returncode == 0 and last == ["survived"], (
            f"seed {seed}: exit {child.returncode} after case {last}: {child.stderr[-2000:]}")
