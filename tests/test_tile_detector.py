"""The judge of the translation metric is checked against ground truth before it judges anything: on rendered
demonstration frames it finds the installed tile and the empty target cell where the simulator says they are."""

from __future__ import annotations

import numpy as np
import pytest

from skillforge.demos.dataset import open_dataset
from skillforge.demos.generate import DemosConfig, generate
from skillforge.env_factory import EnvFactory
from skillforge.tasks.tile.detector import detect_cell, detect_tile, draw_detections


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    from skillforge.config import compose
    from skillforge.plugin_manager import load_plugins

    plugins = load_plugins()
    config = compose(plugins.registry, ["task=tile"], need_learner=False).to_dict()
    cfg = DemosConfig(n=2, validation=0, frames=6, viewing_size=0, workers=0, progress=False, seed=3)
    return open_dataset(generate(EnvFactory(config, plugins=plugins), "tile", cfg, tmp_path_factory.mktemp("det")))


def test_the_installed_tile_and_the_empty_cell_are_found_where_the_simulator_puts_them(dataset):
    for demo in dataset.ids:
        truth = dataset.truth(demo)
        for view in dataset.views:
            frames = dataset.images(demo, view)
            tile, cell = detect_tile(frames[-1]), detect_cell(frames[0])
            assert tile is not None and cell is not None, (demo, view)
            assert np.hypot(*(np.asarray(tile.center) - truth["tile_px"][view][-1])) < 1.5, (demo, view)
            assert np.hypot(*(np.asarray(cell.center) - truth["cell_px"][view])) < 1.5, (demo, view)
            assert tile.distance_to(cell) < 1.5  # the installed tile is on the target cell
            start = detect_tile(frames[0])  # on its stand, away from the cell
            assert start is not None and start.distance_to(cell) > 3.0


def test_nothing_is_found_in_a_plain_image_and_a_drawn_square_is_found_at_its_centre():
    grey = np.full((48, 48, 3), 128, np.uint8)
    assert detect_tile(grey) is None and detect_cell(grey) is None
    image = np.full((48, 48, 3), 220, np.uint8)
    image[10:22, 20:32] = (230, 60, 200)  # a magenta square, centre (26, 16) in pixel-edge coordinates
    tile = detect_tile(image)
    assert tile is not None and np.allclose(tile.center, (26.0, 16.0), atol=0.3) and tile.box == (20, 10, 32, 22)
    drawn = draw_detections(image, tile, None, scale=4)
    assert drawn.shape == (192, 192, 3) and tuple(drawn[40, 100]) == (255, 0, 0)  # the red box's top edge


def test_a_frame_that_is_not_an_rgb_image_is_refused():
    with pytest.raises(ValueError, match="uint8 RGB"):
        detect_tile(np.zeros((48, 48), np.float32))
