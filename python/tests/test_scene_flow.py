"""lt3d.open_scene_flow on the HPLFlowNet layout written by the generator: the pairs' arrays are
the files' (pc1.npy, pc2.npy, index-aligned, so flow = pc2 - pc1), and lt3d.metrics.sceneflow
scores them."""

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
