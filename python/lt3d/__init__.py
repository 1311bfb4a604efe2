"""lt3d from Python: the datasets of long-term 3D point tracking as numpy arrays, lifting of 2D
tracks to 3D, every metric, evaluation and results bundles, from lt3d's C++ library.

    import lt3d
    seq = lt3d.open("synth:kubric:7")          # any data spec the CLI takes
    rgb, depth = seq.rgb(0), seq.depth(0)       # (H, W, 3) uint8, (H, W) float32 metres
    gt = seq.tracks                             # xyz (N, T, 3) world, uv, occluded, valid, ...
    xyz, origin = lt3d.lift(seq, gt.uv, gt.occluded)
    lt3d.tapvid3d.compute_tapvid3d_metrics(...)  # tapnet's signature, lt3d's kernels

Submodules: lt3d.tapvid (tapnet compute_tapvid_metrics), lt3d.tapvid3d (tapnet
compute_tapvid3d_metrics), lt3d.metrics (seed paper 3D, PointOdyssey pips2, scene flow).
Errors: ValueError for bad arguments and lt3d.FormatError (a ValueError) for malformed files,
lt3d.IoError (an OSError) for missing ones, each naming the argument or file.
"""

import builtins
import csv
import json
import os
from typing import Dict, List, Optional, Sequence as _Seq, Tuple, Union

import numpy as np

from . import _lt3d
from . import metrics, tapvid, tapvid3d
from ._lt3d import FormatError, IoError, SceneFlowPair, Sequence, TrackSet
from ._lt3d import num_threads, set_num_threads

__all__ = [
    "open", "list_sequences", "open_scene_flow", "lift", "evaluate", "load_results",
    "write_synth", "info", "data_list", "data_verify", "Results", "Sequence", "TrackSet", "SceneFlowPair", "FormatError", "IoError",
    "DEPTH_ORIGINS", "METRIC_FAMILIES", "set_num_threads", "num_threads", "metrics", "tapvid",
    "tapvid3d",
]

# lift()'s origin codes, by value: where each lifted point's depth came from (lifting/lift.h).
DEPTH_ORIGINS = ("sampled", "interpolated", "held", "none")
# evaluate()'s metric families (reports/evaluate.h).
METRIC_FAMILIES = ("seed3d", "tapvid2d", "tapvid3d", "pointodyssey", "sceneflow", "novelview",
                   "horizon")

PathLike = Union[str, "os.PathLike[str]"]


def open(spec: str, name: Optional[str] = None, root: Optional[PathLike] = None) -> Sequence:  # pylint: disable=redefined-builtin
    """Opens one video of a data spec (``FORMAT:PATH``, e.g. ``hdf5:x.h5``,
    ``pointodyssey:ROOT/test/ani11``, ``tapvid3d:FILE.npz``, ``kubric:DIR``, ``lsfodyssey:DIR``,
    ``synth:kubric:7``; the format is guessed when omitted).

    ``name`` picks a video when the spec names several (see list_sequences); ``root`` is the
    data root for relative paths (else $LT3D_DATA_ROOT, else ~/lt3d_data). Frames load lazily:
    ``seq.rgb(t)``, ``seq.depth(t)``, ``seq.frame(t)``; ``seq.K`` (T,3,3),
    ``seq.cam_from_world`` (T,4,4) and ``seq.tracks`` (the GT TrackSet) are in memory.
    """
    return _lt3d.open(os.fspath(spec), name or "", os.fspath(root) if root else "")


def list_sequences(spec: str, root: Optional[PathLike] = None) -> List[str]:
    """The names of the videos a data spec names (sorted), each accepted by open(spec, name)."""
    return _lt3d.list_sequences(os.fspath(spec), os.fspath(root) if root else "")


def open_scene_flow(spec: str, max_pairs: int = 0,
                    root: Optional[PathLike] = None) -> List[SceneFlowPair]:
    """The scene-flow pairs of a spec (flyingthings, flyingthings-hpl, hdf5 scene-flow files,
    synth:flyingthings:SEED), at most max_pairs of them (0 = all)."""
    if max_pairs < 0:
        raise ValueError(f"max_pairs: {max_pairs} found, expected >= 0")
    return _lt3d.open_scene_flow(os.fspath(spec), max_pairs, os.fspath(root) if root else "")


def lift(seq: Sequence, uv: np.ndarray, occluded: np.ndarray, interp: str = "bilinear",
         valid: Optional[np.ndarray] = None, query_frame: Optional[np.ndarray] = None,
         *, threads: int = 0) -> Tuple[np.ndarray, np.ndarray]:
    """Lifts 2D tracks to 3D with the sequence's depth maps and cameras (lifting/lift.h).

    Args:
      seq: an opened Sequence (its depth maps are read, each frame once).
      uv: [n, t, 2] x, y in OpenCV pixels (t = len(seq)).
      occluded: [n, t] bool; occluded points take their depth from time interpolation.
      interp: depth sampling, 'bilinear', 'nearest' or 'edge-aware'.
      valid: [n, t] bool (None = all valid); query_frame: [n] (None = first visible frame).
      threads: worker threads for this call (0 = every core).

    Returns:
      (xyz, origin): xyz [n, t, 3] float32 world frame, metres (NaN for a track with no depth at
      all); origin [n, t] uint8 indices into DEPTH_ORIGINS.
    """
    return _lt3d.lift(seq, uv, occluded, interp, valid, query_frame, threads)


def evaluate(gt_spec: str, pred: PathLike, metrics: _Seq[str] = ("seed3d",),  # pylint: disable=redefined-outer-name
             query_mode: Optional[str] = None, coords: str = "pixel",
             survival_threshold_m: float = 0.5, tapvid3d_scaling: str = "median",
             tapvid3d_fixed_threshold: bool = False, tapvid3d_min_side: int = 256,
             novel_view_angles_deg: Optional[_Seq[float]] = None,
             bootstrap_resamples: int = 1000, seed: int = 0, out: Optional[PathLike] = None,
             root: Optional[PathLike] = None, *, threads: int = 0) -> dict:
    """``lt3d eval`` as a call: scores the predictions at ``pred`` (one file, or a folder of
    ``<video>.h5`` / ``<video>.npz``) against the GT of ``gt_spec`` and returns the dict that
    ``lt3d eval`` writes to results.json (NaN as None); with ``out`` the bundle (results.json and
    results_per_video.csv) is written there too. ``metrics``: names from METRIC_FAMILIES. The
    other options are those of ``lt3d eval --help`` (reports/evaluate.h)."""
    if isinstance(metrics, str):
        metrics = [metrics]
    return _lt3d.evaluate(
        os.fspath(gt_spec), os.fspath(pred), list(metrics), query_mode, coords,
        survival_threshold_m, tapvid3d_scaling, tapvid3d_fixed_threshold, tapvid3d_min_side,
        None if novel_view_angles_deg is None else [float(a) for a in novel_view_angles_deg],
        bootstrap_resamples, seed, None if out is None else os.fspath(out),
        os.fspath(root) if root else "", threads)


class Results:
    """A results bundle of ``lt3d reproduce`` (or ``lt3d eval``), as load_results reads it.

    Attributes:
      path: the results.json read.
      data: its content (NaN as None).
      per_video: the rows of results_per_video.csv beside it (dicts of strings), [] without one.
    """

    def __init__(self, path: str, data: dict, per_video: List[Dict[str, str]]):
        self.path = path
        self.data = data
        self.per_video = per_video

    def methods(self) -> List[str]:
        """The methods of a reproduce bundle (sorted)."""
        return sorted(self.data.get("methods", {}))

    def metric(self, method: str, role: str, family: str, name: str) -> dict:
        """{'mean', 'ci_low', 'ci_high', 'num_videos'} of one metric of a reproduce bundle."""
        try:
            return self.data["methods"][method][role][family][name]
        except KeyError as error:
            raise KeyError(f"{self.path}: no methods/{method}/{role}/{family}/{name}") from error

    def flat(self) -> Dict[str, float]:
        """The numbers ``lt3d compare`` compares (reports/compare.h): each summary's mean by its
        slash-separated path (``method/role/family/metric`` for reproduce, ``family/metric``
        for eval), its video count under the same key plus ``#videos``; NaN for null."""
        return dict(_lt3d.flatten_results(json.dumps(self.data)))

    def __repr__(self) -> str:
        return f"<lt3d.Results {self.path}: {len(self.per_video)} per-video rows>"


def load_results(path: PathLike) -> Results:
    """Reads a results bundle: a results.json, or the folder holding it (``lt3d reproduce
    --out DIR``), with the results_per_video.csv beside it when there is one."""
    path = os.fspath(path)
    json_path = os.path.join(path, "results.json") if os.path.isdir(path) else path
    try:
        with builtins.open(json_path, encoding="utf-8") as file:
            data = json.load(file)
    except FileNotFoundError as error:
        raise IoError(f"{json_path}: cannot open (expected a results.json or its folder)") from error
    except json.JSONDecodeError as error:
        raise FormatError(f"{json_path}: not valid JSON ({error})") from error
    csv_path = os.path.join(os.path.dirname(json_path), "results_per_video.csv")
    rows: List[Dict[str, str]] = []
    if os.path.exists(csv_path):
        with builtins.open(csv_path, newline="", encoding="utf-8") as file:
            rows = list(csv.DictReader(file))
    return Results(json_path, data, rows)


def write_synth(preset: str, seed: int, format: str, out_dir: PathLike,  # pylint: disable=redefined-builtin
                num_frames: Optional[int] = None, num_tracks: Optional[int] = None,
                width: Optional[int] = None, height: Optional[int] = None) -> dict:
    """``lt3d synth``: renders the synthetic scene PRESET:SEED (optionally smaller) and writes
    it in a dataset's own format under out_dir; returns {'data_spec', 'paths', ...}, whose
    data_spec open() loads. Formats: hdf5, pointodyssey, lsfodyssey, kubric, tapvid3d,
    flyingthings, flyingthings-hpl."""
    return _lt3d.write_synth(preset, seed, format, os.fspath(out_dir), num_frames, num_tracks,
                             width, height)


def info(spec: PathLike, root: Optional[PathLike] = None, sequence: Optional[str] = None,
         max_videos: int = 1, depth_frames: int = 8, max_pairs: int = 8) -> dict:
    """``lt3d info --json``: what a data spec names (its videos' frames, cameras, depth range and
    tracks, or its scene-flow pairs) or what a single data file holds, as a dict.

    ``sequence`` picks one video of a multi-video spec, else the first ``max_videos`` are
    described; ``depth_frames`` frames per video are sampled for the depth range (0 = every
    frame); ``max_pairs`` scene-flow pairs are read (0 = all)."""
    return _lt3d.info(os.fspath(spec), os.fspath(root) if root else "", sequence or "",
                      max_videos, depth_frames, max_pairs)


def data_list(root: Optional[PathLike] = None) -> List[dict]:
    """``lt3d data list``: for every dataset lt3d has a manifest of, where it would be under the
    data root (``root``, else $LT3D_DATA_ROOT, else ~/lt3d_data), whether it is there and how
    complete its splits are, counted by folders (each video's files are not opened; see
    data_verify)."""
    return _lt3d.data_list(os.fspath(root) if root else "")


def data_verify(name: str, root: Optional[PathLike] = None, checksums: bool = False) -> dict:
    """``lt3d data verify NAME``: one dataset's status against its manifest, every video's
    required files checked (and the manifest's sha256 checksums when ``checksums``). Returned
    whether complete or not: ``status["complete"]``, ``status["completeness"]``, and per split
    ``found``, ``expected``, ``incomplete`` (videos lacking files) and ``missing_listed``.
    An unknown name raises ValueError listing the known ones."""
    return _lt3d.data_verify(name, os.fspath(root) if root else "", checksums)
