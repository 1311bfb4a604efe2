"""lt3d.open_scene_flow on the FlyingThings layouts written by the generator: the HPLFlowNet
pairs are their files (pc1.npy, pc2.npy, index-aligned, so flow = pc2 - pc1), the original
release's pairs hold the same points and flows, and lt3d.metrics.sceneflow scores them."""

import glob
import os

import numpy as np
import pytest

import lt3d


@pytest.fixture(scope="module")
def hpl(tmp_path_factory):
    root = tmp_path_factory.mktemp("hpl")
    written = lt3d.write_synth("flyingthings", 4, "flyingthings-hpl", root, num_frames=2)
    return written, lt3d.open_scene_flow(written["data_spec"])


def test_pairs_equal_the_files(hpl):
    written, pairs = hpl
    assert written["num_pairs"] == 1 and len(pairs) == 1
    pair = pairs[0]
    folder = glob.glob(os.path.join(written["paths"][0], "**", "pc1.npy"), recursive=True)
    assert len(folder) == 1
    pc1 = np.load(folder[0])
    pc2 = np.load(os.path.join(os.path.dirname(folder[0]), "pc2.npy"))
    assert pair.pc1.shape == pc1.shape and pair.pc1.dtype == np.float32
    # The loader keeps the files' points (PointPWC's loading flips x and z: compare both ways).
    same = np.array_equal(pair.pc1, pc1)
    flipped = np.array_equal(pair.pc1, pc1 * np.array([-1, 1, -1], np.float32))
    assert same or flipped
    assert np.allclose(pair.pc1 + pair.flow, pc2 * (np.array([-1, 1, -1]) if flipped else 1),
                       atol=1e-5)
    assert not pair.flow.flags.writeable


def test_sceneflow_of_the_pair(hpl):
    _, pairs = hpl
    pair = pairs[0]
    perfect = lt3d.metrics.sceneflow(pair.pc1, pair.flow, pair.flow)
    assert perfect["EPE3D"] == 0.0 and perfect["Acc3DS"] == 1.0 and perfect["Outliers3D"] == 0.0
    # A prediction 20 cm off along x everywhere: EPE 0.2 m exactly (to float32), not within the
    # strict 5 cm unless the GT flow is longer than 4 m.
    shifted = pair.flow + np.array([0.2, 0, 0], np.float32)
    off = lt3d.metrics.sceneflow(pair.pc1, pair.flow, shifted)
    assert off["EPE3D"] == pytest.approx(0.2, abs=1e-6)
    long_flow = np.linalg.norm(pair.flow, axis=1) + 1e-4 > 4.0
    assert off["Acc3DS"] == pytest.approx(long_flow.mean(), abs=1e-12)


def pixel_keys(points):
    """Row-major pixel index of each point of a FlyingThings cloud (f = 1050, c = (479.5, 269.5),
    960 wide), whose back-projection puts it on a pixel centre."""
    p = points.astype(np.float64)
    u = np.rint(p[:, 0] * 1050 / p[:, 2] + 479.5).astype(np.int64)
    v = np.rint(p[:, 1] * 1050 / p[:, 2] + 269.5).astype(np.int64)
    return v * 960 + u


def test_release_layout_holds_the_hpl_points(hpl, tmp_path):
    # The same scene in the original release layout (PFM disparity, disparity change, optical
    # flow): its pair back-projects every kept pixel, the HPL pair a random 8192 of them, so each
    # HPL point is a release point of the same pixel, with the same flow up to the PFMs' float32
    # rounding (< 1e-5 m here). The flow of another pixel (the nearest wrong answer) is centimetres
    # off, as computed below.
    _, hpl_pairs = hpl
    written = lt3d.write_synth("flyingthings", 4, "flyingthings", tmp_path, num_frames=2)
    release = lt3d.open_scene_flow(written["data_spec"])
    assert len(release) == 1
    pair, sample = release[0], hpl_pairs[0]
    assert np.allclose(pair.K, [[1050, 0, 479.5], [0, 1050, 269.5], [0, 0, 1]])
    release_keys, sample_keys = pixel_keys(pair.pc1), pixel_keys(sample.pc1)
    order = np.argsort(release_keys)
    pos = np.clip(np.searchsorted(release_keys[order], sample_keys), 0, len(order) - 1)
    assert (release_keys[order][pos] == sample_keys).all()
    match = order[pos]
    assert np.abs(pair.pc1[match] - sample.pc1).max() < 1e-5
    assert np.abs(pair.flow[match] - sample.flow).max() < 1e-5
    wrong = np.abs(pair.flow[np.roll(match, 1)] - sample.flow).max(axis=1)
    assert np.median(wrong) > 1e-3
