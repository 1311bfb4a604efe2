# Type stubs of the C++ extension lt3d._lt3d (python/*.cc). Use the lt3d package: its functions
# (lt3d/__init__.py, tapvid.py, tapvid3d.py, metrics.py) hold the defaults and docstrings and
# call these.
from typing import Dict, List, Mapping, Optional, Sequence as _Seq, Tuple

import numpy as np

class FormatError(ValueError): ...
class IoError(OSError): ...

class TrackSet:
    """Point tracks: read-only numpy views of the C++ arrays."""
    @property
    def num_tracks(self) -> int: ...
    @property
    def num_frames(self) -> int: ...
    @property
    def xyz(self) -> np.ndarray:
        """(N, T, 3) float32, world frame, metres."""
    @property
    def uv(self) -> np.ndarray:
        """(N, T, 2) float32, OpenCV pixels (top-left pixel centre at (0, 0))."""
    @property
    def occluded(self) -> np.ndarray:
        """(N, T) bool."""
    @property
    def valid(self) -> np.ndarray:
        """(N, T) bool: GT defined (in frame, in front of the camera)."""
    @property
    def query_frame(self) -> np.ndarray:
        """(N,) int32; -1 for a track never queried."""
    @property
    def query_xyz(self) -> np.ndarray:
        """(N, 3) float32, world frame."""
    @property
    def query_uv(self) -> np.ndarray:
        """(N, 2) float32, pixels."""

class Sequence:
    """One video: lazily loaded frames, in-memory cameras and GT tracks."""
    def __len__(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def source_format(self) -> str: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def query_mode(self) -> str: ...
    def rgb(self, t: int) -> Optional[np.ndarray]:
        """(H, W, 3) uint8 RGB of frame t."""
    def depth(self, t: int) -> Optional[np.ndarray]:
        """(H, W) float32 planar depth (metres) of frame t; 0, NaN, inf: none."""
    def frame(self, t: int) -> Dict[str, Optional[np.ndarray]]:
        """{'rgb', 'depth', 'mask', 'normals'} of frame t in one load."""
    @property
    def K(self) -> np.ndarray:
        """(T, 3, 3) float64 intrinsics."""
    @property
    def cam_from_world(self) -> np.ndarray:
        """(T, 4, 4) float64: x_in_cam = cam_from_world[t] @ x_in_world."""
    @property
    def tracks(self) -> Optional[TrackSet]: ...

class SceneFlowPair:
    """A scene-flow sample."""
    @property
    def name(self) -> str: ...
    @property
    def pc1(self) -> np.ndarray: ...
    @property
    def pc2(self) -> np.ndarray: ...
    @property
    def flow(self) -> np.ndarray: ...
    @property
    def rgb1(self) -> Optional[np.ndarray]: ...
    @property
    def rgb2(self) -> Optional[np.ndarray]: ...
    @property
    def valid(self) -> Optional[np.ndarray]: ...
    @property
    def K(self) -> Optional[np.ndarray]: ...

def set_num_threads(n: int) -> int: ...
def num_threads() -> int: ...
def open(spec: str, name: str, root: str) -> Sequence: ...
def list_sequences(spec: str, root: str) -> List[str]: ...
def open_scene_flow(spec: str, max_pairs: int, root: str) -> List[SceneFlowPair]: ...
def lift(seq: Sequence, uv: np.ndarray, occluded: np.ndarray, interp: str,
         valid: Optional[np.ndarray], query_frame: Optional[np.ndarray],
         threads: int) -> Tuple[np.ndarray, np.ndarray]: ...
def evaluate(gt_spec: str, pred: str, metrics: List[str], query_mode: Optional[str], coords: str,
             survival_threshold_m: float, tapvid3d_scaling: str, tapvid3d_fixed_threshold: bool,
             tapvid3d_min_side: int, novel_view_angles_deg: Optional[List[float]],
             bootstrap_resamples: int, seed: int, out: Optional[str], root: str,
             threads: int) -> dict: ...
def flatten_results(text: str) -> List[Tuple[str, float]]: ...
def write_synth(preset: str, seed: int, format: str, out_dir: str, num_frames: Optional[int],
                num_tracks: Optional[int], width: Optional[int], height: Optional[int]) -> dict: ...
def info(input: str, root: str, sequence: str, max_videos: int, depth_frames: int,
         max_pairs: int) -> dict: ...
def data_list(root: str) -> List[dict]: ...
def data_verify(name: str, root: str, checksums: bool) -> dict: ...

class _tapvid:
    @staticmethod
    def compute_tapvid_metrics(query_points: np.ndarray, gt_occluded: np.ndarray,
                               gt_tracks: np.ndarray, pred_occluded: np.ndarray,
                               pred_tracks: np.ndarray, query_mode: str,
                               get_trackwise_metrics: bool, threads: int) -> Mapping[str, np.ndarray]: ...

class _tapvid3d:
    @staticmethod
    def compute_tapvid3d_metrics(gt_occluded: np.ndarray, gt_tracks: np.ndarray,
                                 pred_occluded: np.ndarray, pred_tracks: np.ndarray,
                                 intrinsics_params: np.ndarray, get_trackwise_metrics: bool,
                                 scaling: str, query_points: Optional[np.ndarray],
                                 use_fixed_metric_threshold: bool,
                                 local_neighborhood_thresh: Optional[float],
                                 order: str, threads: int) -> Mapping[str, np.ndarray]: ...

class _metrics:
    @staticmethod
    def seed3d(gt_tracks: np.ndarray, pred_tracks: np.ndarray, gt_occluded: np.ndarray,
               pred_occluded: np.ndarray, query_frames: np.ndarray, valid: Optional[np.ndarray],
               query_mode: str, survival_threshold_m: float, threads: int) -> Dict[str, float]: ...
    @staticmethod
    def pointodyssey_pips2(gt_tracks: np.ndarray, pred_tracks: np.ndarray, valids: np.ndarray,
                           width: int, height: int,
                           survival_threshold_px: float) -> Dict[str, float]: ...
    @staticmethod
    def sceneflow(pc1: np.ndarray, sf_gt: np.ndarray, sf_pred: np.ndarray, focal: float,
                  cx: float, cy: float) -> Dict[str, float]: ...
