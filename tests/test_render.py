"""The offscreen renderer's group mask: the pixels where a geom group is what the camera sees."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from skillforge.errors import SceneError
from skillforge.render import CameraRenderer

# a red box in group 2 half hidden behind a grey one in group 0, seen from above, on a floor in group 0
SCENE = """
<mujoco>
  <visual><quality shadowsize="0" offsamples="0"/></visual>
  <worldbody>
    <camera name="top" pos="0 0 2" xyaxes="1 0 0 0 1 0" fovy="60"/>
    <geom name="floor" type="plane" size="2 2 0.1" rgba="0.3 0.3 0.3 1"/>
    <body pos="0.15 0 0.2"><geom name="behind" type="box" size="0.3 0.3 0.1" group="2" rgba="1 0 0 1"/></body>
    <body pos="-0.25 0 0.6"><geom name="front" type="box" size="0.3 0.3 0.1" rgba="0.6 0.6 0.6 1"/></body>
  </worldbody>
</mujoco>
"""


@pytest.fixture()
def scene():
    model = mujoco.MjModel.from_xml_string(SCENE)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    renderer = CameraRenderer(model, {"top": (48, 48)})
    yield model, data, renderer
    renderer.close()


def test_the_group_mask_is_where_the_groups_geoms_are_seen_and_the_frame_is_the_plain_one(scene):
    model, data, renderer = scene
    image, shown = renderer.render_with_group(data, "top", 2)
    assert np.array_equal(image, renderer.render(data, "top"))
    ids = renderer.render_geoms(data, "top")
    assert np.array_equal(shown, ids == model.geom("behind").id)
    assert 50 < shown.sum() < 0.5 * shown.size
    model.geom_group[model.geom("front").id] = 3  # hidden: the whole red box is seen
    _, unhidden = renderer.render_with_group(data, "top", 2)
    assert unhidden.sum() > shown.sum() + 50 and not (shown & ~unhidden).any()


def test_a_group_no_camera_draws_is_refused(scene):
    _, data, renderer = scene
    with pytest.raises(SceneError, match="geom group 4 is not drawn by default"):
        renderer.render_with_group(data, "top", 4)
