"""lt3d.info, lt3d.data_list and lt3d.data_verify: `lt3d info --json`, `lt3d data list` and
`lt3d data verify` as library calls that return dicts (loaders/describe.h,
data_manifest/manifest.h)."""

import json
import pathlib
import subprocess

import pytest

import lt3d


def test_info_describes_what_open_loads():
    # A seed outside every fixed range of the tests: the description must come from the data.
    spec = "synth:kubric:31337"
    seq = lt3d.open(spec)
    info = lt3d.info(spec)
    fields = info["fields"]
    assert info["name"] == spec
    assert fields["name"] == seq.name
    assert fields["frames"] == str(len(seq))
    assert fields["image size"].startswith(f"{seq.width} x {seq.height}")
    assert fields["tracks"] == str(seq.tracks.num_tracks)
    assert fields["query mode"] == seq.query_mode


def test_info_and_data_list_equal_the_cli(tmp_path, lt3d_binary):
    write_kubric_dataset(tmp_path, [12])
    cli_info = subprocess.run([str(lt3d_binary), "info", "synth:odyssey:77", "--json"],
                              check=True, capture_output=True, text=True).stdout
    assert lt3d.info("synth:odyssey:77") == json.loads(cli_info)
    listed = tmp_path / "list.json"
    subprocess.run([str(lt3d_binary), "data", "--root", str(tmp_path), "list", "--json",
                    str(listed)], check=True, stdout=subprocess.DEVNULL)
    assert lt3d.data_list(tmp_path) == json.loads(listed.read_text(encoding="utf-8"))


def test_info_describes_scene_flow_pairs_and_single_files(tmp_path):
    pairs = lt3d.info("synth:flyingthings:5", max_pairs=2)["fields"]
    assert pairs["pairs"] == "2"  # max_pairs honoured (the preset has more)
    assert pairs["pc1 points per pair"] == "[8192, 8192]"
    written = lt3d.write_synth("kubric", 9, "hdf5", tmp_path, num_frames=3, num_tracks=5,
                               width=32, height=24)
    single = lt3d.info(pathlib.Path(written["paths"][0]))
    shapes = {e["name"]: e["fields"]["shape"] for e in single["entries"] if "shape" in e["fields"]}
    assert shapes["/frames/depth"] == "(3, 24, 32)"  # T, H, W as written
    assert shapes["/tracks/occluded"] == "(5, 3)"  # N, T


def test_info_bad_arguments_raise_value_error(tmp_path):
    with pytest.raises(ValueError, match="max_videos"):
        lt3d.info("synth:kubric:7", max_videos=0)
    with pytest.raises(ValueError, match="max_pairs"):
        lt3d.info("synth:flyingthings:5", max_pairs=-1)
    with pytest.raises(OSError):
        lt3d.info(tmp_path / "absent.h5")


def write_kubric_dataset(root, seeds):
    split = root / "kubric" / "validation"
    for seed in seeds:
        lt3d.write_synth("kubric", seed, "kubric", split, num_frames=2, width=16, height=16)
    return split


def test_data_verify_counts_videos_and_names_what_a_video_lacks(tmp_path):
    split = write_kubric_dataset(tmp_path, [3, 4])
    status = lt3d.data_verify("kubric", root=tmp_path)
    assert status["present"] and status["complete"], status
    (validation,) = status["splits"]
    assert validation["found"] == 2 and validation["incomplete"] == []

    videos = sorted(p for p in split.iterdir() if p.is_dir())
    (videos[1] / "data_ranges.json").unlink()
    status = lt3d.data_verify("kubric", root=tmp_path)
    assert not status["complete"]
    (line,) = status["splits"][0]["incomplete"]
    assert line.startswith(videos[1].name) and "data_ranges.json" in line, line


def test_data_list_reports_every_manifest_and_which_are_present(tmp_path):
    write_kubric_dataset(tmp_path, [6])
    statuses = {s["name"]: s for s in lt3d.data_list(tmp_path)}
    assert {"kubric", "pointodyssey", "flyingthings3d", "tapvid3d", "lsfodyssey"} <= set(statuses)
    assert statuses["kubric"]["present"]
    assert statuses["kubric"]["splits"][0]["found"] == 1
    assert not statuses["pointodyssey"]["present"]
    assert pathlib.Path(statuses["kubric"]["root"]) == tmp_path / "kubric"


def test_data_verify_unknown_name_lists_the_known_ones(tmp_path):
    with pytest.raises(ValueError, match="known: .*kubric"):
        lt3d.data_verify("no-such-dataset", root=tmp_path)
