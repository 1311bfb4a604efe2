"""lt3d.open on every synthetic format: the arrays Python gets are those the C++ loaders read.

One small synthetic scene is written in each format the generator writes (lt3d.write_synth, the
library call behind `lt3d synth`), then opened with lt3d.open. Where numpy reads the files itself
(the .npz of TAPVid-3D, PointOdyssey and LSFOdyssey) the arrays are compared with the file's
own arrays after the conversion the format's spec states (formats.md); the canonical HDF5 copy,
which holds the generator's float32 arrays unchanged, is compared with those and with the
synth:PRESET:SEED spec's geometry (uv is the projection of xyz with K and cam_from_world)."""

import numpy as np
import pytest

import lt3d

PRESET, SEED = "kubric", 11
SIZE = dict(num_frames=6, num_tracks=24, width=64, height=48)
FORMATS = ("hdf5", "pointodyssey", "lsfodyssey", "tapvid3d", "kubric")


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    root = tmp_path_factory.mktemp("synth")
    out = {}
    for fmt in FORMATS:
        result = lt3d.write_synth(PRESET, SEED, fmt, root / fmt, **SIZE)
        out[fmt] = (result, lt3d.open(result["data_spec"]))
    return out


def project(K, cam_from_world, xyz):
    """uv of world points xyz [n, t, 3] seen by per-frame cameras."""
    x_in_cam = np.einsum("tij,ntj->nti", cam_from_world[:, :3, :3], xyz) + cam_from_world[:, :3, 3]
    uv = np.einsum("tij,ntj->nti", K, x_in_cam)
    return uv[..., :2] / uv[..., 2:3], x_in_cam


def test_every_format_opens_with_the_scene_shape(written):
    for fmt, (result, seq) in written.items():
        assert isinstance(seq, lt3d.Sequence)
        assert (len(seq), seq.width, seq.height) == (6, 64, 48), fmt
        assert seq.K.shape == (6, 3, 3) and seq.cam_from_world.shape == (6, 4, 4), fmt
        assert result["num_frames"] == 6 and seq.name, fmt
        rgb = seq.rgb(0)
        assert rgb.shape == (48, 64, 3) and rgb.dtype == np.uint8, fmt
        assert not rgb.flags.writeable, fmt
        tracks = seq.tracks
        assert tracks is not None and tracks.xyz.shape[1:] == (6, 3), fmt
        with pytest.raises(IndexError):
            seq.rgb(6)


def test_hdf5_holds_the_generator_geometry(written):
    # The projection of the GT xyz with the sequence's K and cam_from_world is its uv, to float32
    # rounding (< 1e-3 px); a one-frame shift of the cameras (the nearest wrong answer) moves
    # the points by whole pixels, as computed below.
    _, seq = written["hdf5"]
    tracks = seq.tracks
    assert tracks.xyz.dtype == np.float32 and tracks.occluded.dtype == np.bool_
    valid = tracks.valid
    uv, x_in_cam = project(seq.K, seq.cam_from_world, tracks.xyz.astype(np.float64))
    error = np.abs(uv - tracks.uv)[valid]
    assert valid.sum() > 50 and error.max() < 1e-3
    shifted, _ = project(np.roll(seq.K, 1, 0), np.roll(seq.cam_from_world, 1, 0),
                         tracks.xyz.astype(np.float64))
    assert np.abs(shifted - tracks.uv)[valid].max() > 0.5
    assert (x_in_cam[..., 2][valid] > 0).all()
    # K as the generator states it: fx = fy = 35/32 * W, principal point the image centre.
    assert np.allclose(seq.K[0], [[70, 0, 31.5], [0, 70, 23.5], [0, 0, 1]])
    depth = seq.depth(0)
    assert depth.shape == (48, 64) and depth.dtype == np.float32
    # The depth under a visible point is that point's depth (up to the surface slope within
    # half a pixel); the next frame's depth map is the wrong answer and misses by more.
    visible = valid[:, 0] & ~tracks.occluded[:, 0]
    cols = np.clip(np.rint(tracks.uv[visible, 0, 0]).astype(int), 0, 63)
    rows = np.clip(np.rint(tracks.uv[visible, 0, 1]).astype(int), 0, 47)
    z = x_in_cam[visible, 0, 2]
    assert np.median(np.abs(depth[rows, cols] - z) / z) < 0.02


def test_npz_formats_equal_their_files(written):
    # TAPVid-3D: tracks_XYZ (T,N,3) in camera frames, visibility (T,N), fx_fy_cx_cy, extrinsics.
    result, seq = written["tapvid3d"]
    data = np.load(result["paths"][0])
    tracks = seq.tracks
    fx, fy, cx, cy = data["fx_fy_cx_cy"]
    assert np.allclose(seq.K, [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], atol=1e-12)
    assert np.allclose(seq.cam_from_world, data["extrinsics_w2c"], atol=1e-9)
    _, x_in_cam = project(seq.K, seq.cam_from_world, tracks.xyz.astype(np.float64))
    assert np.allclose(x_in_cam, data["tracks_XYZ"].transpose(1, 0, 2), atol=1e-5)
    assert (tracks.occluded == ~data["visibility"].T).all()
    assert (tracks.query_frame == np.rint(data["queries_xyt"][:, 2])).all()

    # PointOdyssey: anno.npz, frame-major float16 trajectories, cam_from_world extrinsics.
    result, seq = written["pointodyssey"]
    anno = np.load(result["paths"][0] + "/anno.npz")
    tracks = seq.tracks
    assert (tracks.uv == anno["trajs_2d"].transpose(1, 0, 2).astype(np.float32)).all()
    assert (tracks.xyz == anno["trajs_3d"].transpose(1, 0, 2).astype(np.float32)).all()
    assert (tracks.valid == anno["valids"].T.astype(bool)).all()
    assert (tracks.occluded == ~anno["visibs"].T.astype(bool)).all()
    assert np.allclose(seq.K, anno["intrinsics"].astype(np.float64), atol=1e-9)
    # float16 poses are re-orthonormalised into a rotation: within float16 precision.
    assert np.allclose(seq.cam_from_world, anno["extrinsics"].astype(np.float64), atol=5e-3)

    # LSFOdyssey: track_g (T,N,5) = x, y, z, visible, valid; deps (T,1,H,W) float16.
    result, seq = written["lsfodyssey"]
    folder = str(result["paths"][0])
    track_g = np.load(folder + "/track.npz")["track_g"]
    tracks = seq.tracks
    assert (tracks.uv == track_g[..., :2].transpose(1, 0, 2)).all()
    assert (tracks.valid == (track_g[..., 4].T > 0.5)).all()
    assert (tracks.occluded == ~(track_g[..., 3].T > 0.5)).all()
    intris = np.load(folder + "/intris.npz")
    assert np.allclose(seq.K, intris["intris"][0], atol=1e-4)
    assert np.allclose(seq.cam_from_world, intris["extris"][0], atol=1e-5)
    deps = np.load(folder + "/deps.npz")["deps"]
    for t in (0, 5):
        assert (seq.depth(t) == deps[t, 0].astype(np.float32)).all()


def test_formats_agree_with_the_hdf5_copy(written):
    _, ref = written["hdf5"]
    for fmt in ("pointodyssey", "lsfodyssey", "tapvid3d"):
        _, seq = written[fmt]
        assert np.allclose(seq.K, ref.K, atol=1e-4), fmt
        atol = 5e-3 if fmt == "pointodyssey" else 1e-5
        assert np.allclose(seq.cam_from_world, ref.cam_from_world, atol=atol), fmt
    # Kubric's raw worker files hold the frames losslessly (PNG) and the camera; the loader
    # derives its own tracks, so only the frames and cameras are the hdf5 copy's.
    _, kubric = written["kubric"]
    assert np.allclose(kubric.K, ref.K, atol=1e-4)
    assert np.allclose(kubric.cam_from_world, ref.cam_from_world, atol=1e-4)
    assert (kubric.rgb(3) == ref.rgb(3)).all()
    # The lsfodyssey copy's depth is the hdf5 copy's rounded to float16 (relative 2^-11).
    _, lsf = written["lsfodyssey"]
    d_ref, d_lsf = ref.depth(2), lsf.depth(2)
    has = d_ref > 0
    assert np.abs(d_lsf[has] - d_ref[has]).max() <= d_ref[has].max() * 2.0 ** -10


def test_frame_views_share_memory_and_outlive_their_sequence(written):
    _, seq = written["hdf5"]
    frame = seq.frame(1)
    assert set(frame) == {"rgb", "depth", "mask", "normals"}
    assert (frame["rgb"] == seq.rgb(1)).all() and (frame["depth"] == seq.depth(1)).all()
    assert frame["rgb"].base is not None  # a view of the C++ frame, not a copy
    xyz = lt3d.open(written["hdf5"][0]["data_spec"]).tracks.xyz
    total = float(xyz.sum())  # the Sequence and TrackSet objects are gone; the view keeps them
    assert total == float(seq.tracks.xyz.sum())


def test_synth_spec_and_list(written):
    seq = lt3d.open(f"synth:{PRESET}:{SEED}")
    assert seq.name == f"{PRESET}_seed{SEED}" and len(seq) == 24 and seq.width == 256
    assert lt3d.list_sequences(written["hdf5"][0]["data_spec"]) == [written["hdf5"][1].name]
    with pytest.raises(ValueError, match="nosuchformat"):
        lt3d.open("nosuchformat:x")
    with pytest.raises(OSError):
        lt3d.open("hdf5:/nonexistent/file.h5")
