"""lt3d.lift, lt3d.evaluate and lt3d.load_results on a small synthetic scene.

The prediction is the GT moved into each frame's camera, with seeded noise, written as a
TAPVid-3D .npz (tracks_XYZ (T,N,3) + visibility (T,N)) with numpy: lt3d's evaluation reads it
back into the world frame with the GT cameras."""

import json
import pathlib
import subprocess

import numpy as np
import pytest

import lt3d

REPO = pathlib.Path(__file__).resolve().parents[2]
SIZE = dict(num_frames=8, num_tracks=40, width=80, height=64)


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    root = tmp_path_factory.mktemp("eval")
    written = lt3d.write_synth("kubric", 21, "hdf5", root, **SIZE)
    seq = lt3d.open(written["data_spec"])
    tracks = seq.tracks
    rng = np.random.default_rng(5)
    xyz = tracks.xyz.astype(np.float64) + rng.normal(0, 0.03, tracks.xyz.shape)
    cam = seq.cam_from_world
    x_in_cam = np.einsum("tij,ntj->nti", cam[:, :3, :3], xyz) + cam[:, :3, 3]
    pred_occluded = tracks.occluded ^ (rng.random(tracks.occluded.shape) < 0.1)
    pred = root / "pred.npz"
    np.savez(pred, tracks_XYZ=x_in_cam.transpose(1, 0, 2), visibility=~pred_occluded.T)
    return dict(root=root, spec=written["data_spec"], seq=seq, pred=pred, xyz=xyz,
                pred_occluded=pred_occluded)


def test_lift_gt_uv_recovers_gt_xyz(scene):
    # Lifting the GT's own uv with the scene's depth gives back the GT points where they are
    # visible (sampled depth, origin 0), to within the depth maps' sampling (< 2 cm median);
    # lifting the uv of the previous frame (the nearest wrong answer) misses by more.
    seq = scene["seq"]
    tracks = seq.tracks
    xyz, origin = lt3d.lift(seq, tracks.uv, tracks.occluded, interp="bilinear",
                            valid=tracks.valid, query_frame=tracks.query_frame)
    assert xyz.shape == tracks.xyz.shape and xyz.dtype == np.float32
    assert origin.shape == tracks.occluded.shape and origin.dtype == np.uint8
    visible = tracks.valid & ~tracks.occluded
    assert lt3d.DEPTH_ORIGINS[int(np.bincount(origin[visible]).argmax())] == "sampled"
    sampled = visible & (origin == 0)
    error = np.linalg.norm(xyz - tracks.xyz, axis=-1)[sampled]
    assert sampled.sum() > 100 and np.median(error) < 0.02
    wrong, _ = lt3d.lift(seq, np.roll(tracks.uv, 1, axis=1), tracks.occluded, "bilinear")
    wrong_error = np.linalg.norm(wrong - tracks.xyz, axis=-1)[sampled]
    assert np.nanmedian(wrong_error) > 2 * np.median(error)
    nearest, _ = lt3d.lift(seq, tracks.uv, tracks.occluded, interp="nearest")
    assert not np.array_equal(nearest, xyz)
    with pytest.raises(ValueError, match="interp"):
        lt3d.lift(seq, tracks.uv, tracks.occluded, interp="cubic")
    with pytest.raises(ValueError, match=r"uv: shape \(40, 7, 2\) found, expected \(n, t, 2\)"):
        lt3d.lift(seq, tracks.uv[:, :7], tracks.occluded)


def test_evaluate_matches_the_metric_functions(scene):
    seq = scene["seq"]
    tracks = seq.tracks
    result = lt3d.evaluate(scene["spec"], scene["pred"], metrics=["seed3d", "tapvid3d"],
                           bootstrap_resamples=50)
    assert result["schema"] == "lt3d-eval-1" and result["videos"] == [seq.name]
    per_video = result["per_video"][seq.name]
    direct = lt3d.metrics.seed3d(tracks.xyz, scene["xyz"], tracks.occluded,
                                 scene["pred_occluded"], tracks.query_frame, valid=tracks.valid,
                                 query_mode=per_video["query_mode"])
    assert set(per_video["seed3d"]) == set(direct)
    for name, value in direct.items():
        # Same counts from the same kernels; the prediction went through float32 and back.
        assert per_video["seed3d"][name] == pytest.approx(value, abs=1e-9), name
    assert 0.05 < direct["delta_avg"] < 0.95  # 3 cm noise: neither all nor no points within
    assert result["seed3d"]["delta_avg"] == pytest.approx(direct["delta_avg"], abs=1e-12)


def test_evaluate_writes_and_load_results_reads_the_bundle(scene, tmp_path):
    out = tmp_path / "results.json"
    result = lt3d.evaluate(scene["spec"], scene["pred"], metrics="seed3d", out=out,
                           bootstrap_resamples=50)
    with open(out, encoding="utf-8") as file:
        assert json.load(file) == result  # the dict is the file, NaN as None in both
    loaded = lt3d.load_results(tmp_path)
    assert loaded.data == result and loaded.path == str(out)
    assert [row["video"] for row in loaded.per_video] == [scene["seq"].name]
    flat = loaded.flat()
    assert flat["seed3d/delta_avg"] == result["summary"]["seed3d"]["delta_avg"]["mean"]
    assert flat["seed3d/delta_avg#videos"] == 1
    with pytest.raises(OSError):
        lt3d.load_results(tmp_path / "missing")


def test_load_results_of_a_reproduce_bundle(tmp_path):
    # The layout `lt3d reproduce` writes: methods/<method>/<role>/<family>/<metric>/{mean, ...}.
    bundle = {"schema": "lt3d-reproduce-1", "methods": {"klt+bilinear": {"kubric": {"seed3d": {
        "delta_avg": {"mean": 0.25, "ci_low": 0.2, "ci_high": 0.3, "num_videos": 2}}}}}}
    (tmp_path / "results.json").write_text(json.dumps(bundle), encoding="utf-8")
    (tmp_path / "results_per_video.csv").write_text(
        "method,role,video,family,metric,value\nklt+bilinear,kubric,v0,seed3d,delta_avg,0.25\n",
        encoding="utf-8")
    loaded = lt3d.load_results(tmp_path)
    assert loaded.methods() == ["klt+bilinear"]
    assert loaded.metric("klt+bilinear", "kubric", "seed3d", "delta_avg")["mean"] == 0.25
    assert loaded.flat() == {"klt+bilinear/kubric/seed3d/delta_avg": 0.25,
                             "klt+bilinear/kubric/seed3d/delta_avg#videos": 2.0}
    assert loaded.per_video[0]["value"] == "0.25"
    with pytest.raises(KeyError, match="tapvid3d"):
        loaded.metric("klt+bilinear", "kubric", "tapvid3d", "average_jaccard")


def test_evaluate_equals_the_cli(scene, tmp_path, lt3d_binary):
    # `lt3d eval` and lt3d.evaluate make the same results.json.
    binary = lt3d_binary
    cli_out = tmp_path / "cli.json"
    subprocess.run([str(binary), "-q", "eval", "--gt", scene["spec"], "--pred", str(scene["pred"]),
                    "--metrics", "seed3d,tapvid3d", "--bootstrap", "50", "--out", str(cli_out)],
                   check=True, stdout=subprocess.DEVNULL)
    with open(cli_out, encoding="utf-8") as file:
        cli = json.load(file)
    result = lt3d.evaluate(scene["spec"], scene["pred"], metrics=["seed3d", "tapvid3d"],
                           bootstrap_resamples=50)
    # "pred" is the path as each was given it (the same string here).
    assert cli == result
