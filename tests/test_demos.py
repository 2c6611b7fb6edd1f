"""Demonstration datasets: two real tile demonstrations generated, read back without skillforge, and every
damaged file refused with a message naming it."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from skillforge.demos.dataset import open_dataset
from skillforge.demos.generate import DemosConfig, context_seeds, generate
from skillforge.env_factory import EnvFactory
from skillforge.errors import DatasetError


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    from skillforge.config import compose
    from skillforge.plugin_manager import load_plugins

    plugins = load_plugins()
    config = compose(plugins.registry, ["task=tile"], need_learner=False).to_dict()
    cfg = DemosConfig(n=2, validation=0, frames=6, viewing_size=64, workers=0, progress=False)
    return generate(EnvFactory(config, plugins=plugins), "tile", cfg, tmp_path_factory.mktemp("runs"))


def test_two_demonstrations_are_written_time_normalised_and_installed(dataset):
    ds = open_dataset(dataset)
    assert ds.ids == ("demo_0000", "demo_0001") and ds.views == ("iso", "bottom") and ds.frames == 6
    videos, demo_index, views = ds.videos()
    assert videos.shape == (4, 6, 48, 48, 3) and videos.dtype == np.uint8
    assert demo_index.tolist() == [0, 0, 1, 1] and views == ["iso", "bottom", "iso", "bottom"]
    for demo_id in ds.ids:
        assert ds.meta(demo_id)["success"]  # the demonstrator installed the tile
        truth = ds.truth(demo_id)
        assert len(truth["time"]) == 6 and truth["stroke"][0] == "reach" and truth["stroke"][-1] == "rest"
        cell, tile = np.asarray(truth["cell_center"]), np.asarray(truth["tile_pos"])
        assert np.linalg.norm(tile[-1][:2] - cell[:2]) < 0.015  # resting on the target cell at the end
    assert not (videos[:, 0] == videos[:, -1]).all()  # the scene changed between first and last frame


def test_the_files_read_with_numpy_opencv_and_json_alone(dataset):
    import cv2

    header = json.loads((dataset / "dataset.json").read_text())
    assert header["format"] == "skillforge-demos" and header["version"] == 1
    frames = np.load(dataset / "demo_0000" / "frames_iso.npy")
    assert frames.shape == (6, 48, 48, 3)
    video = cv2.VideoCapture(str(dataset / "demo_0000" / "video_iso.mp4"))
    ok, frame = video.read()
    assert ok and frame.shape == (64, 64, 3)
    assert set(json.loads((dataset / "split.json").read_text())) == {"train", "validation"}


def test_context_seeds_of_demos_and_evaluation_never_meet():
    demos, evals = set(context_seeds(0, 1000, "demos")), set(context_seeds(0, 1000, "eval"))
    assert len(demos) == 1000 and not demos & evals
    assert context_seeds(1, 5, "eval") != context_seeds(0, 5, "eval")


@pytest.mark.parametrize("damage, message", [
    ("missing", "is missing"),
    ("truncated", "truncated"),
    ("corrupt", "checksum"),
    ("version", "format version 2"),
    ("split", "not in dataset.json"),
])
def test_a_damaged_dataset_is_refused_naming_the_file(dataset, tmp_path, damage, message):
    copy = tmp_path / "copy"
    shutil.copytree(dataset, copy)
    frames = copy / "demo_0001" / "frames_bottom.npy"
    if damage == "missing":
        frames.unlink()
    elif damage == "truncated":
        frames.write_bytes(frames.read_bytes()[:100])
    elif damage == "corrupt":
        data = bytearray(frames.read_bytes())
        data[-10] ^= 0xFF
        frames.write_bytes(bytes(data))
    elif damage == "version":
        header = json.loads((copy / "dataset.json").read_text())
        header["version"] = 2
        (copy / "dataset.json").write_text(json.dumps(header))
    else:
        (copy / "split.json").write_text(json.dumps({"train": ["demo_0009"], "validation": []}))
    with pytest.raises(DatasetError, match=message) as error:
        open_dataset(copy)
    assert "\n" not in str(error.value)
    if damage in ("missing", "truncated", "corrupt"):
        assert "frames_bottom.npy" in str(error.value)
