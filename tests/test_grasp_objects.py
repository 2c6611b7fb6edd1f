"""The grasp task's object sets: procedural family, construction tools, user folders, and how they simulate."""

import collections
import colorsys
import hashlib
import json
import time

import mujoco
import numpy as np
import pytest
import trimesh

from skillforge import ConfigError, SceneError
from skillforge.tasks.grasp.objects import (
    ALL_TOOLS,
    CATEGORIES,
    SELECTION_CATEGORIES,
    SELECTION_TOOLS,
    TEST_TOOLS,
    TRAIN_TOOLS,
    GeomPart,
    ObjectModel,
    load_object_set,
)
from skillforge.tasks.grasp.objects.mesh_dir import cache_dir

JAW_OPENING = 0.088
PAD_FORCE, PAD_FRICTION = 20.0, 1.0


def _drop(obj: ObjectModel, seconds: float = 1.0, quat=(1.0, 0.0, 0.0, 0.0)):
    """Drop ``obj`` onto a floor with the grasp physics (NOTES); the compiled model and the final state."""
    spec = mujoco.MjSpec()
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1], friction=[0.7, 0.005, 0.0001])
    upright = quat == (1.0, 0.0, 0.0, 0.0)  # any other way up, clear the object's bounding sphere
    height = obj.half_height + 0.005 if upright else np.hypot(obj.bounding_radius, obj.half_height) + 0.005
    body = spec.worldbody.add_body(name="obj", pos=[0, 0, height], quat=list(quat))
    body.add_freejoint()
    obj.add_to_body(spec, body, prefix="obj/")
    model = spec.compile()
    data = mujoco.MjData(model)
    for _ in range(int(seconds / model.opt.timestep)):
        mujoco.mj_step(model, data)
    return model, data


def _grasp_width(obj: ObjectModel, min_pad_length: float = 0.02) -> float:
    """Narrowest horizontal width of any part across which a 20 mm pad has room: what the jaw can close on."""
    yaw = np.radians(np.arange(0, 180, 5))
    across = np.c_[np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)]
    along = np.c_[-np.sin(yaw), np.cos(yaw), np.zeros_like(yaw)]
    best = np.inf
    for part in obj.parts:
        width = part.supports(across) + part.supports(-across)
        length = part.supports(along) + part.supports(-along)
        if (length >= min_pad_length).any():
            best = min(best, float(width[length >= min_pad_length].min()))
    return best


@pytest.fixture(scope="module", params=[1, 2, 3], ids=["revision1", "revision2", "revision3"])
def random_family(request):
    return [*load_object_set("random", revision=request.param), *load_object_set("random_heldout", revision=request.param)]


def test_revision_1_is_the_family_every_earlier_result_used_and_revision_2_adds_bladed_objects():
    first = load_object_set("random")[:40]  # its hash before revisions existed (tests pin it so it cannot drift)
    assert hashlib.sha256("".join(o.fingerprint() for o in first).encode()).hexdigest()[:16] == "a92f166ed22dd86c"
    revised = load_object_set("random", revision=2)
    bladed = [o for o in revised if "bladed" in o.description]
    assert 0.1 < len(bladed) / len(revised) < 0.2
    thinnest = min(float(p.bounds[1][2] - p.bounds[0][2]) for o in bladed for p in o.parts)
    assert thinnest < 0.004  # blades 3-6 mm thick: thinner than any part of revision 1
    with pytest.raises(ConfigError, match=r"revision 4 is unknown \(task.objects.random_revision\); valid: 1, 2, 3"):
        load_object_set("random", revision=4)


def test_revision_3_adds_the_four_shape_families_and_no_blades():
    families = collections.Counter(o.description.split(" (")[0].split()[-1] for o in load_object_set("random", revision=3))
    for family in ("offset_blade", "cranked", "long_flat", "frame"):
        assert 0.05 < families[family] / 900 < 0.13, family
    assert "bladed" not in families and set(families) >= {"hull", "chain", "branch", "dumbbell", "cluster", "flat"}
    first = load_object_set("random", revision=3)[:40]  # the family the lab's revision-3 candidate trained on
    assert hashlib.sha256("".join(o.fingerprint() for o in first).encode()).hexdigest()[:16] == "10c04d73ecee58a2"


def test_revision_3_shapes_rest_as_drawn_on_the_floor():
    """Raised handles rest their far end on the floor, frames lie on all their bars: nothing tips or sinks."""
    shapes = [o for o in load_object_set("random", revision=3)[:160]
              if o.description.split(" (")[0].split()[-1] in ("offset_blade", "cranked", "long_flat", "frame")]
    assert len(shapes) > 40
    for obj in shapes:
        model, data = _drop(obj)
        assert np.abs(data.qvel).max() < 0.02, obj.name
        assert np.degrees(np.arccos(np.clip(data.xmat[1][8], -1, 1))) < 10, obj.name
        assert abs(data.qpos[2] - obj.half_height) < 0.008, obj.name


def test_random_sets_are_deterministic_for_a_seed_and_differ_across_seeds():
    first, again, other = (load_object_set("random", seed=s) for s in (0, 0, 1))
    for i in (0, 17, 899):
        assert first[i].fingerprint() == again[i].fingerprint()
        assert first[i].mass == again[i].mass and first[i].friction == again[i].friction
    assert sum(first[i].fingerprint() != other[i].fingerprint() for i in range(50)) == 50


def test_the_family_holds_1000_distinct_shapes_and_training_never_sees_the_held_out_ones(random_family):
    train, heldout = load_object_set("random"), load_object_set("random_heldout")
    assert (len(train), len(heldout)) == (900, 100)
    assert not set(train.names()) & set(heldout.names())
    prints = [obj.fingerprint() for obj in random_family]
    assert len(set(prints)) == 1000
    assert not set(prints[:900]) & set(prints[900:])


def test_random_objects_stay_in_the_documented_ranges_and_fit_the_jaw(random_family):
    for obj in random_family:
        assert 0.03 - 1e-9 <= 2 * obj.half_extents.max() <= 0.30 + 1e-9, obj.name
        assert 0.05 - 1e-9 <= obj.mass <= 1.5 and 0.5 <= obj.friction[0] <= 1.2, obj.name
        assert 1 <= len(obj.parts) <= 4 and obj.category == "random"
        assert all(len(p.vertices) <= 64 for p in obj.parts if p.kind == "mesh")
        assert _grasp_width(obj, min_pad_length=0.01) <= 0.075, obj.name
    kinds = {p.kind for obj in random_family for p in obj.parts}
    assert kinds == {"box", "sphere", "capsule", "cylinder", "ellipsoid", "mesh"}


def test_random_parts_weigh_what_their_material_looks_like(random_family):
    """Density follows the look (steel is grey and heavy, foam light): what a policy can learn to balance."""
    from skillforge.tasks.grasp.objects.random_objects import MATERIALS

    steel_low = MATERIALS["steel"][0][0]
    mixed = 0
    for obj in random_family:
        densities = [p.relative_density for p in obj.parts]
        assert all(any(lo <= d <= hi for (lo, hi), *_ in MATERIALS.values()) for d in densities), obj.name
        for part in obj.parts:
            _, saturation, _ = colorsys.rgb_to_hsv(*part.rgba[:3])
            if part.relative_density >= steel_low:
                assert saturation <= 0.08 + 1e-6, obj.name
        mixed += len(obj.parts) > 1 and max(densities) > 2 * min(densities)
    assert mixed > 200  # about half the multi-part objects are of several materials


def test_objects_are_built_lazily_and_cheaply():
    objects = load_object_set("random", seed=5)
    start = time.perf_counter()
    for i in range(200):
        objects[i]
    assert (time.perf_counter() - start) / 200 < 0.005  # ~0.3 ms measured
    assert objects[3] is objects.get("random_0003")  # built once, then kept


def test_sample_draws_distinct_objects_reproducibly():
    objects = load_object_set("random")
    five = objects.sample(np.random.default_rng(4), 5)
    assert len({o.name for o in five}) == 5
    assert [o.name for o in objects.sample(np.random.default_rng(4), 5)] == [o.name for o in five]
    tools = load_object_set("tools")
    assert len(tools.sample(np.random.default_rng(0), 8)) == 8  # more than the set holds: repeats


def _every_tool():
    """The 18 tools of Table 1, the six of the selection set, the validation shapes and the held-out tools."""
    return [*load_object_set("tools_all"), *(load_object_set("tools_select").get(n) for n in SELECTION_TOOLS),
            *load_object_set("tools_shapes"), *load_object_set("tools_heldout"), *load_object_set("tools_fresh")]


def test_every_tool_rests_as_drawn_with_its_exact_mass():
    for obj in _every_tool():
        model, data = _drop(obj)
        assert model.body_mass[1] == pytest.approx(obj.mass, rel=0.01)
        assert np.isfinite(data.qpos).all()
        assert np.abs(data.qvel).max() < 1e-3, obj.name
        tilt = np.degrees(np.arccos(np.clip(data.xmat[1][8], -1, 1)))
        assert tilt < 10, (obj.name, tilt)
        assert abs(data.qpos[2] - obj.half_height) < 0.008, obj.name  # lies on the floor, nothing sunk in


def test_a_sample_of_random_objects_compiles_settles_and_weighs_right():
    rng = np.random.default_rng(0)
    objects = load_object_set("random").sample(rng, 70) + load_object_set("random_heldout").sample(rng, 30)
    resting, tumbled = 0, 0
    for obj in objects:
        model, data = _drop(obj)
        assert model.body_mass[1] == pytest.approx(obj.mass, rel=0.01)
        assert np.isfinite(data.qpos).all() and np.abs(data.qvel).max() < 2.0, obj.name
        resting += np.abs(data.qvel[:3]).max() < 0.02
    for obj in objects[:30]:  # dropped any way up: no explosion, ends on the floor
        quat = rng.normal(size=4)
        model, data = _drop(obj, quat=tuple(quat / np.linalg.norm(quat)))
        assert np.isfinite(data.qpos).all() and np.abs(data.qvel[:3]).max() < 1.0, obj.name
        assert 0.0 < data.qpos[2] < np.hypot(obj.bounding_radius, obj.half_height)
        tumbled += 1
    # condim 4 has no rolling friction: a few round objects (dumbbells, blobs) still roll after 1 s
    assert resting >= 95 and tumbled == 30


def test_bladed_objects_settle_on_their_thin_blades_without_sinking_or_tunnelling():
    bladed = [o for o in load_object_set("random", revision=2)[:200] if "bladed" in o.description][:15]
    for obj in bladed:
        model, data = _drop(obj)
        assert np.isfinite(data.qpos).all() and np.abs(data.qvel).max() < 2.0, obj.name
        assert abs(data.qpos[2] - obj.half_height) < 0.008, obj.name  # on the floor, not through it


def test_compiled_meshes_sit_where_the_model_says():
    objects = [load_object_set("tools_all").get(n) for n in ("flashlight", "scissors", "screwdriver")]
    objects += [o for o in load_object_set("random", seed=2)[:40] if o.parts[0].kind == "mesh"][:5]
    for obj in objects:
        spec = mujoco.MjSpec()
        obj.add_to_body(spec, spec.worldbody.add_body(name="obj"), prefix="o/")
        model = spec.compile()
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        for i, part in enumerate(obj.parts):
            if part.kind != "mesh":
                continue
            geom = model.geom(f"o/geom{i}")
            mesh = model.mesh(f"o/mesh{i}")
            verts = model.mesh_vert[mesh.vertadr[0]:mesh.vertadr[0] + mesh.vertnum[0]]
            world = data.geom_xpos[geom.id] + verts @ data.geom_xmat[geom.id].reshape(3, 3).T
            np.testing.assert_allclose(world.min(axis=0), part.bounds[0], atol=1e-6)
            np.testing.assert_allclose(world.max(axis=0), part.bounds[1], atol=1e-6)


def test_bounding_radius_contains_every_yaw_and_hugs_the_object(random_family):
    angles = np.radians(np.arange(0, 360, 0.5))
    directions = np.c_[np.cos(angles), np.sin(angles), np.zeros_like(angles)]
    for obj in [*_every_tool(), *random_family[::10]]:
        reach = max(p.supports(directions).max() for p in obj.parts)  # max over the parts of |xy|
        assert reach - 1e-9 <= obj.bounding_radius <= reach * 1.0013, obj.name


def test_tool_sets_follow_table_1():
    assert load_object_set("tools").names() == list(TEST_TOOLS)
    assert sorted(load_object_set("tools_all").names()) == sorted(ALL_TOOLS) and len(ALL_TOOLS) == 18
    assert set(load_object_set("tools_train").names()) == set(ALL_TOOLS) - set(TEST_TOOLS) == set(TRAIN_TOOLS)
    assert {load_object_set("tools").get(n).category for n in TEST_TOOLS} == set(CATEGORIES)
    assert all(len(names) == 3 for names in CATEGORIES.values())


def test_the_selection_set_is_the_training_tools_and_six_more_in_no_other_set():
    names = load_object_set("tools_select").names()
    assert names == [*TRAIN_TOOLS, *SELECTION_TOOLS] and len(set(names)) == 18
    assert not set(SELECTION_TOOLS) & set(ALL_TOOLS)  # neither a test tool nor a training-category tool
    assert set(SELECTION_CATEGORIES) == {"flat", "clamp"}
    assert {load_object_set("tools_select").get(n).category for n in SELECTION_TOOLS} == {"flat", "clamp"}


@pytest.mark.parametrize("name, length, mass", [
    ("hammer", (0.28, 0.40), (0.5, 0.8)), ("pipe", (0.30, 0.50), (0.25, 0.55)),
    ("scissors", (0.15, 0.25), (0.05, 0.15)), ("clamp", (0.20, 0.30), (0.35, 0.8)),
    ("rebar", (0.33, 0.37), (0.30, 0.40)), ("cordless_drill", (0.20, 0.30), (1.0, 1.6)),
])
def test_test_tools_have_real_dimensions(name, length, mass):
    obj = load_object_set("tools").get(name)
    assert length[0] <= 2 * obj.half_extents.max() <= length[1]
    assert mass[0] <= obj.mass <= mass[1]


def test_pipe_and_rebar_diameters():
    tools = load_object_set("tools")
    assert 2 * tools.get("pipe").half_extents[1] == pytest.approx(0.0422, abs=1e-4)  # 1-1/4 in NPS
    assert 2 * tools.get("rebar").half_extents[1] == pytest.approx(0.0127, abs=1e-4)  # #4 bar


def test_every_tool_fits_the_tray_the_jaw_and_the_grip_force():
    for obj in _every_tool():
        assert _grasp_width(obj) <= 0.08 < JAW_OPENING, obj.name
        assert obj.mass * 9.81 < 2 * PAD_FRICTION * PAD_FORCE, obj.name
        assert 2 * obj.half_extents[:2].max() <= 0.36, obj.name  # lies flat in the 0.40 m tray
        assert obj.description


def test_unknown_specs_and_names_fail_in_one_line():
    valid = ("random, random_heldout, tools, tools_all, tools_train, tools_select, tools_shapes, tools_heldout, "
             "tools_fresh, dir:PATH")
    with pytest.raises(ConfigError, match=f"valid: {valid}"):
        load_object_set("toolz")
    with pytest.raises(ConfigError, match="did you mean hammer"):
        load_object_set("tools").get("hamer")
    with pytest.raises(ConfigError, match="random_0000"):
        load_object_set("random").get("cube")


def test_parts_validate_their_inputs():
    with pytest.raises(SceneError, match="kind"):
        GeomPart(kind="cone", size=(1, 1, 1))
    with pytest.raises(SceneError, match="vertex"):
        GeomPart(kind="mesh", vertices=np.zeros((2, 3)))
    with pytest.raises(SceneError, match="2 positive size values"):
        GeomPart(kind="capsule", size=(0.01, 0.0, 0.0))


def _l_shape() -> trimesh.Trimesh:
    """A closed, non-convex L prism (10 x 10 cm, arms 3 cm wide, 3 cm thick)."""
    outline = np.array([[0, 0], [0.1, 0], [0.1, 0.03], [0.03, 0.03], [0.03, 0.1], [0, 0.1]])
    verts = np.vstack([np.c_[outline, np.zeros(6)], np.c_[outline, np.full(6, 0.03)]])
    caps = [(0, 1, 2), (0, 2, 3), (0, 3, 5), (3, 4, 5)]
    faces = [c[::-1] for c in caps] + [tuple(i + 6 for i in c) for c in caps]
    for i in range(6):
        j = (i + 1) % 6
        faces += [(i, j, j + 6), (i, j + 6, i + 6)]
    return trimesh.Trimesh(verts, np.array(faces))


@pytest.fixture()
def tool_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    folder = tmp_path / "mytools"
    folder.mkdir()
    trimesh.creation.box((0.10, 0.04, 0.03)).export(folder / "block.obj")
    _l_shape().export(folder / "bracket.stl")
    (folder / "knob.xml").write_text(
        '<mujoco><worldbody><body><geom type="capsule" size="0.01 0.05" mass="0.2"/>'
        '<geom type="box" pos="0.06 0 0" size="0.02 0.02 0.02" mass="0.1"/></body></worldbody></mujoco>')
    (folder / "categories.json").write_text(json.dumps({"bracket": "clamp"}))
    (folder / "block.json").write_text(json.dumps({"mass": 0.3, "friction": 0.9}))
    return folder


def test_a_folder_of_meshes_loads_one_object_per_file(tool_dir):
    objects = load_object_set(f"dir:{tool_dir}", density=1000.0)
    assert objects.names() == ["block", "bracket", "knob"]
    block, bracket, knob = objects
    assert len(block.parts) == 1 and block.mass == 0.3 and block.friction[0] == 0.9  # convex: as is; sidecar
    np.testing.assert_allclose(2 * block.half_extents, [0.10, 0.04, 0.03], atol=1e-9)
    assert len(bracket.parts) > 1 and bracket.category == "clamp"  # CoACD split the L
    assert bracket.mass == pytest.approx(1000.0 * 0.000153, rel=1e-6)  # density x mesh volume
    assert knob.mass == pytest.approx(0.3) and [p.kind for p in knob.parts] == ["capsule", "box"]
    assert any(cache_dir().glob("*/parts.npz"))
    assert not [p for p in tool_dir.iterdir() if p.suffix not in (".obj", ".stl", ".xml", ".json")]
    for obj in objects:
        model, data = _drop(obj)
        assert model.body_mass[1] == pytest.approx(obj.mass, rel=0.01) and np.isfinite(data.qpos).all()


def test_mesh_scale_scales_files_and_the_cache_serves_the_second_load(tool_dir):
    load_object_set(f"dir:{tool_dir}")
    start = time.perf_counter()
    half = load_object_set(f"dir:{tool_dir}", mesh_scale=0.5, density=1000.0)
    assert time.perf_counter() - start < 0.5  # no second decomposition
    np.testing.assert_allclose(2 * half.get("block").half_extents, [0.05, 0.02, 0.015], atol=1e-9)
    np.testing.assert_allclose(2 * half.get("bracket").half_extents, [0.05, 0.05, 0.015], atol=1e-6)
    assert half.get("bracket").mass == pytest.approx(1000.0 * 0.000153 / 8, rel=1e-6)


@pytest.mark.parametrize("files, message", [
    ({}, "holds no .obj"),
    ({"notes.txt": "hi", "block.obj": None}, "notes.txt has an unknown extension"),
    ({"broken.stl": "solid x\nendsolid x\n"}, "broken.stl holds no triangles"),
    ({"empty.obj": ""}, "empty.obj holds no triangles"),
    ({"sheet.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n"}, "sheet.obj is flat"),
    ({"block.obj": None, "block.json": '{"mas": 1}'}, "block.json has unknown key 'mas'"),
    ({"plane.xml": '<mujoco><worldbody><body><geom type="plane" size="1 1 1"/></body></worldbody></mujoco>'},
     "plane.xml: geom 0"),
])
def test_bad_folders_raise_one_line_scene_errors_naming_the_file(tmp_path, files, message):
    for name, text in files.items():
        if text is None:
            trimesh.creation.box((0.1, 0.04, 0.03)).export(tmp_path / name)
        else:
            (tmp_path / name).write_text(text)
    with pytest.raises(SceneError, match=message) as info:
        load_object_set(f"dir:{tmp_path}")
    assert "\n" not in str(info.value)


def test_a_missing_folder_and_wrong_units_are_named(tmp_path):
    with pytest.raises(SceneError, match="does not exist"):
        load_object_set(f"dir:{tmp_path / 'nope'}")
    trimesh.creation.box((0.1, 0.04, 0.03)).export(tmp_path / "block.obj")
    with pytest.raises(SceneError, match="block.obj is 100 m across.*mesh_scale"):
        load_object_set(f"dir:{tmp_path}", mesh_scale=1000.0)


@pytest.mark.parametrize("spec, module, table, kinds, others", [
    ("tools_shapes", "tools_shapes", "SHAPE_CATEGORIES",
     {"offset_blade": ("pointing_trowel", "notched_trowel"), "bent_bar": ("nail_puller", "hex_key_large"),
      "long_flat": ("box_level", "steel_rule"), "frame": ("coping_saw", "speed_square")},
     ("tools_all", "tools_select")),
    ("tools_heldout", "tools_heldout", "HELDOUT_CATEGORIES",
     {"offset_blade": ("margin_trowel", "tuck_pointer"), "bent_bar": ("cats_paw", "flat_pry_bar"),
      "long_flat": ("torpedo_level", "magnesium_float"), "frame": ("junior_hacksaw", "rebar_stirrup")},
     ("tools_all", "tools_select", "tools_shapes")),
    ("tools_fresh", "tools_fresh", "FRESH_CATEGORIES",
     {"offset_blade": ("concrete_edger", "gauging_trowel"), "bent_bar": ("brick_jointer", "rebar_hickey"),
      "long_flat": ("flat_file", "aluminium_angle"), "frame": ("hacksaw", "wheel_spacer")},
     ("tools_all", "tools_select", "tools_shapes", "tools_heldout")),
])
def test_the_shape_and_heldout_sets_have_two_tools_in_each_of_four_kinds_shared_with_no_other_set(
        spec, module, table, kinds, others):
    import importlib

    assert getattr(importlib.import_module(f"skillforge.tasks.grasp.objects.{module}"), table) == kinds
    tools = load_object_set(spec)
    assert len(tools) == 8 and {tools.get(n).category for n in tools.names()} == set(kinds)
    assert not set(tools.names()) & {name for other in others for name in load_object_set(other).names()}
