"""The context translator: Table 1's shapes, eqs. 5-7 learning, the pairs, the files, translate()."""

import os
import signal
from dataclasses import replace

import numpy as np
import pytest
import torch
from torch import nn

from skillforge.errors import CheckpointError, ConfigError
from skillforge.plugins.learners.context_translation.checkpoint import TranslatorFileError, load_translator
from skillforge.plugins.learners.context_translation.config import (
    ContextTranslationConfig,
    apply_preset,
    config_from_dict,
    config_to_dict,
    preset_config,
)
from skillforge.plugins.learners.context_translation.images import frames_to_tensor, tensor_to_frames
from skillforge.plugins.learners.context_translation.model import ContextTranslator
from skillforge.plugins.learners.context_translation.pairs import PairSampler
from skillforge.plugins.learners.context_translation.training import measure_losses, train, translate


def demo_videos(demos: int = 3, views: int = 2, frames: int = 6, size: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """A red square moving from a demo's start to its goal over the demo's own background colour, seen from
    ``views`` views (the second mirrored, its background reversed): (demos * views, frames, size, size, 3)."""
    rng = np.random.default_rng(0)
    yy, xx = np.mgrid[:size, :size]
    videos, ids = [], []
    for demo in range(demos):
        background = rng.integers(40, 200, size=3)
        start, goal = rng.uniform(0.2, 0.4, 2) * size, rng.uniform(0.6, 0.8, 2) * size
        for view in range(views):
            video = np.empty((frames, size, size, 3), np.uint8)
            video[:] = background if view == 0 else background[::-1]
            for t in range(frames):
                y, x = start + (goal - start) * t / (frames - 1)
                if view == 1:
                    y, x = x, y
                video[t][(abs(yy - y) <= size / 8) & (abs(xx - x) <= size / 8)] = (220, 30, 30)
            videos.append(video)
            ids.append(demo)
    return np.stack(videos), np.array(ids)


def small_config(preset: str, steps: int = 2, size: int = 16) -> ContextTranslationConfig:
    cfg = preset_config(preset)
    return replace(cfg, model=replace(cfg.model, image_size=size),
                   train=replace(cfg.train, steps=steps, batch_size=8, log_every=1))


# --- Table 1 ---------------------------------------------------------------------------------------------------

def test_the_paper_preset_has_table_1s_layers():
    model = ContextTranslator(preset_config("paper").model)
    convs = [m for m in model.encoder.modules() if isinstance(m, nn.Conv2d)]
    assert [c.out_channels for c in convs] == [32, 16, 16, 8]
    assert [c.stride[0] for c in convs] == [1, 2, 1, 2]
    deconvs = [m for m in model.decoder.modules() if isinstance(m, nn.ConvTranspose2d)]
    assert [d.out_channels for d in deconvs] == [16, 16, 32, 3]
    assert [d.stride[0] for d in deconvs] == [2, 1, 2, 1]
    assert model.context_encoder is not None  # the text's separate En_t
    frames = torch.zeros(2, 3, 48, 48)
    z, maps = model.encoder(frames)
    assert z.shape == (2, 100) and maps[-1].shape == (2, 8, 12, 12)
    assert model.translator(z, z).shape == (2, 100)
    assert model.decoder(z).shape == (2, 3, 48, 48)


def test_the_skip_connection_decoder_takes_the_first_frame_maps_and_keeps_the_shapes():
    model = ContextTranslator(preset_config("default").model).eval()
    assert model.context_encoder is None  # shared
    frames = torch.rand(2, 3, 48, 48) * 2 - 1
    out = model(frames, frames, frames)
    assert out.translation.shape == out.reconstruction.shape == (2, 3, 48, 48)
    assert out.z_trans.shape == out.z_target.shape == (2, 100)
    assert out.translation.abs().max() <= 1.0  # the input's range
    with pytest.raises(ValueError, match="context_maps"):
        model.decoder(out.z_trans)


def test_the_image_size_is_a_parameter_and_must_divide_by_the_strides():
    model = ContextTranslator(replace(preset_config("paper").model, image_size=24))
    assert model.translate(torch.zeros(3, 3, 24, 24), torch.zeros(1, 3, 24, 24)).shape == (3, 3, 24, 24)
    with pytest.raises(ConfigError, match="multiple of 4"):
        ContextTranslator(replace(preset_config("paper").model, image_size=50))


def test_presets_set_the_papers_text_and_the_authors_code_and_name_the_known_ones():
    paper, default = preset_config("paper"), preset_config("default")
    assert not paper.model.shared_encoder and not paper.model.skip_connections
    assert (paper.loss.w_trans, paper.loss.w_rec, paper.loss.w_align) == (1.0, 1.0, 1.0)
    assert paper.train.learning_rate == 1e-4
    assert default.model.shared_encoder and default.model.skip_connections
    assert apply_preset(paper, "default") == default == replace(ContextTranslationConfig(), preset="default")
    assert config_from_dict(config_to_dict(paper)) == paper
    with pytest.raises(ConfigError, match="presets: paper, default"):
        apply_preset(default, "fast")


def test_frames_go_to_minus_one_one_and_back_unchanged():
    frames = np.random.default_rng(0).integers(0, 256, (2, 5, 4, 3), dtype=np.uint8)
    tensor = frames_to_tensor(frames)
    assert tensor.shape == (2, 3, 5, 4) and tensor.min() >= -1 and tensor.max() <= 1
    np.testing.assert_array_equal(tensor_to_frames(tensor), frames)


# --- eqs. 5-7 --------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("preset", ["paper", "default"])
def test_each_loss_falls_on_a_tiny_set(preset):
    """40 Adam steps at a test-sized learning rate (the presets' 1e-4 needs hundreds): every part of the first
    logged step's loss is clearly above the mean of the last five."""
    videos, ids = demo_videos()
    cfg = small_config(preset, steps=40)
    cfg = replace(cfg, train=replace(cfg.train, learning_rate=1e-3))
    history = train(videos, ids, cfg, seed=0, progress=False).history
    for part in ("translation", "reconstruction", "alignment"):
        late = np.mean([row[part] for row in history[-5:]])
        assert late < 0.7 * history[0][part], (part, history[0], history[-5:])


# --- pairs -----------------------------------------------------------------------------------------------------

def test_pairs_cross_demonstrations_and_repeat_for_the_same_seed():
    videos, ids = demo_videos(demos=3, frames=4)
    sampler = PairSampler(videos, ids)
    batch = sampler.sample(500, np.random.default_rng(7))
    assert np.all(ids[batch.source_video] != ids[batch.target_video])
    assert set(batch.target_video) == set(range(len(videos)))  # every partner is drawn
    np.testing.assert_array_equal(batch.source, videos[batch.source_video, batch.time])
    np.testing.assert_array_equal(batch.context, videos[batch.target_video, 0])
    np.testing.assert_array_equal(batch.target, videos[batch.target_video, batch.time])
    again = sampler.sample(500, np.random.default_rng(7))
    np.testing.assert_array_equal(again.source_video, batch.source_video)
    np.testing.assert_array_equal(again.time, batch.time)


def test_one_demonstration_cannot_make_pairs():
    videos, ids = demo_videos(demos=1, frames=2)
    with pytest.raises(ValueError, match="at least 2") as info:
        PairSampler(videos, ids)
    assert "\n" not in str(info.value)


# --- files and translate() -------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    videos, ids = demo_videos()
    path = tmp_path_factory.mktemp("ct") / "translator.pt"
    logged = []
    result = train(videos, ids, small_config("default", steps=3), seed=0, progress=False, checkpoint_path=path,
                   on_log=lambda step, parts, sample: logged.append((step, parts, sample)))
    return videos, result, path, logged


def test_training_logs_each_part_and_hands_the_tracer_uint8_frames(trained):
    _, result, _, logged = trained
    assert [row["step"] for row in result.history] == [1, 2, 3]
    assert {"translation", "reconstruction", "alignment", "total", "seconds"} <= set(result.history[0])
    step, parts, sample = logged[-1]
    assert step == 3 and parts["total"] == result.history[-1]["total"]
    assert set(sample) == {"source", "target_first_frame", "translation", "ground_truth"}
    assert all(frames.dtype == np.uint8 and frames.shape == (4, 16, 16, 3) for frames in sample.values())


def test_a_checkpoint_loads_back_to_the_same_outputs(trained):
    videos, result, path, _ = trained
    model, config = load_translator(path)
    assert config == result.config and not model.training
    frames = frames_to_tensor(videos[0])
    context = frames_to_tensor(videos[2, :1])
    with torch.no_grad():
        torch.testing.assert_close(model.translate(frames, context), result.model.eval().translate(frames, context))
    batch = PairSampler(videos, np.array([0, 0, 1, 1, 2, 2])).sample(8, np.random.default_rng(0))
    assert measure_losses(model, batch, config.loss) == measure_losses(result.model, batch, config.loss)
    assert not list(path.parent.glob(".*tmp*"))  # the temp file was renamed into place


def test_frames_in_a_translator_file_are_stored_deflated_and_read_back_to_the_byte(tmp_path):
    """The films' frames are most of a file (a 200-demonstration translator: 9.7 MB raw, 2.3 MB deflated); weights
    stay as they are, and a format-1 file (frames raw, as pretrained:tile-translator) still reads."""
    from skillforge.plugins.learners.context_translation.checkpoint import (
        read_translator_file,
        save_translator_payload,
    )
    from skillforge.plugins.learners.context_translation.plugin import PRETRAINED_DIR

    old = PRETRAINED_DIR / "tile-translator.pt"
    payload = read_translator_file(old)
    assert payload["format_version"] == 1
    again = read_translator_file(save_translator_payload(tmp_path / "packed.pt", payload))
    assert again["format_version"] == 2 and (tmp_path / "packed.pt").stat().st_size < old.stat().st_size / 2
    for section in ("sources", "sequences"):
        for key, value in payload[section].items():
            if isinstance(value, torch.Tensor):
                assert again[section][key].dtype == value.dtype and torch.equal(again[section][key], value)
    for key, value in payload["model_state"].items():
        assert torch.equal(again["model_state"][key], value)


def test_translate_gives_a_uint8_video_of_the_source_length(trained):
    videos, result, _, _ = trained
    out = translate(result.model, videos[0], videos[2, 0], batch_size=4)
    assert out.dtype == np.uint8 and out.shape == videos[0].shape
    np.testing.assert_array_equal(out, translate(result.model, videos[0], videos[2, 0]))  # eval: no dropout


@pytest.mark.parametrize("damage", ["missing", "truncated", "corrupt"])
def test_a_broken_translator_file_is_a_one_line_error_naming_it(trained, tmp_path, damage):
    _, _, path, _ = trained
    broken = tmp_path / "broken.pt"
    data = path.read_bytes()
    if damage == "truncated":
        broken.write_bytes(data[: len(data) // 2])
    elif damage == "corrupt":
        broken.write_bytes(bytes(np.random.default_rng(0).integers(0, 256, len(data), dtype=np.uint8)))
    with pytest.raises(TranslatorFileError) as info:
        load_translator(broken)
    message = str(info.value)
    assert str(broken) in message and "\n" not in message
    assert isinstance(info.value, CheckpointError)


def test_validation_keeps_the_best_scoring_weights_in_the_result_and_the_file(tmp_path):
    videos, ids = demo_videos()
    scores, kept = iter([0.2, 0.9, 0.5]), {}

    def validate(model):
        score = next(scores)
        kept[score] = {k: v.clone() for k, v in model.state_dict().items()}
        assert not model.training  # judged as it will be used: no dropout, running batch-norm statistics
        return {"score": score}

    path = tmp_path / "translator.pt"
    result = train(videos, ids, small_config("default", steps=6), seed=0, progress=False, checkpoint_path=path,
                   validate=validate, validate_every=2)
    assert result.best_step == 4 and [row["step"] for row in result.validation] == [2, 4, 6]
    assert all(torch.equal(v, kept[0.9][k]) for k, v in result.model.state_dict().items())
    loaded, _ = load_translator(path)
    assert all(torch.equal(v, kept[0.9][k]) for k, v in loaded.state_dict().items())


def test_a_training_stopped_and_resumed_from_its_state_equals_the_straight_one(tmp_path):
    """resume.py: weights, Adam, the pair sampler's RNG, torch's RNG (dropout), history and the best so far."""
    from skillforge.interrupts import StopRequests
    from skillforge.plugins.learners.context_translation.resume import load_state

    videos, ids = demo_videos()
    scores = {2: 0.5, 4: 0.9, 6: 0.7, 8: 0.6}

    def validate_at(steps):
        return lambda model: {"score": scores[steps.pop(0)]}

    straight = train(videos, ids, small_config("default", steps=8), seed=3, progress=False,
                     validate=validate_at([2, 4, 6, 8]), validate_every=2)

    state_path = tmp_path / "training_state.pt"
    with StopRequests(quiet=True) as stops:  # a Ctrl-C arriving during step 5
        def on_log(step, parts, sample):
            if step == 5:
                os.kill(os.getpid(), signal.SIGINT)

        first = train(videos, ids, small_config("default", steps=8), seed=3, progress=False, stops=stops,
                      on_log=on_log, validate=validate_at([2, 4]), validate_every=2, state_path=state_path,
                      state_extra={"dataset": "d"})
    assert first.stopped_at == 5
    state = load_state(tmp_path)
    assert state.step == 5 and state.best[1] == 4 and state.extra == {"dataset": "d"}
    resumed = train(videos, ids, small_config("default", steps=8), seed=3, progress=False, resume=state,
                    validate=validate_at([6, 8]), validate_every=2)
    assert resumed.best_step == straight.best_step == 4
    assert [r["step"] for r in resumed.history] == [r["step"] for r in straight.history]
    for a, b in zip(resumed.history, straight.history, strict=True):
        assert a["total"] == pytest.approx(b["total"], rel=1e-6)
    for name, value in straight.model.state_dict().items():
        torch.testing.assert_close(resumed.model.state_dict()[name], value)


def test_a_broken_or_foreign_training_state_is_a_one_line_error(tmp_path):
    from skillforge.plugins.learners.context_translation.resume import load_state

    with pytest.raises(CheckpointError, match="no training_state.pt"):
        load_state(tmp_path)
    (tmp_path / "training_state.pt").write_bytes(b"not a torch file")
    with pytest.raises(CheckpointError, match="corrupt or truncated") as info:
        load_state(tmp_path)
    assert "\n" not in str(info.value)
