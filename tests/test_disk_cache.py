"""skillforge.disk_cache: entries round-trip exactly, a torn or missing one reads as None, nothing is left half-written."""

import os

import numpy as np

from skillforge.disk_cache import cache_folder, read_arrays, write_arrays


def test_an_entry_round_trips_exactly_and_a_torn_or_missing_one_reads_as_none(tmp_path):
    arrays = {"q": np.random.default_rng(0).normal(size=(5, 7)), "phase": np.array(["carry", "thread"])}
    write_arrays(tmp_path / "a" / "entry.npz", arrays)
    read = read_arrays(tmp_path / "a" / "entry.npz")
    assert read.keys() == arrays.keys() and all(np.array_equal(read[k], arrays[k]) for k in arrays)
    (tmp_path / "a" / "entry.npz").write_bytes(b"torn")
    assert read_arrays(tmp_path / "a" / "entry.npz") is None and read_arrays(tmp_path / "missing.npz") is None
    assert [p.name for p in (tmp_path / "a").iterdir()] == ["entry.npz"]  # no temporary file left


def test_an_unwritable_cache_costs_a_recomputation_and_raises_nothing(tmp_path):
    (tmp_path / "blocked").write_text("a file where the cache's folder would be")
    write_arrays(tmp_path / "blocked" / "entry.npz", {"x": np.zeros(3)})
    assert read_arrays(tmp_path / "blocked" / "entry.npz") is None and sorted(os.listdir(tmp_path)) == ["blocked"]


def test_the_cache_folder_follows_the_environment_and_can_be_turned_off(tmp_path, monkeypatch):
    monkeypatch.setenv("SKILLFORGE_CACHE_DIR", str(tmp_path))
    assert cache_folder("tile-starts", "k") == tmp_path / "tile-starts" / "k"
    monkeypatch.setenv("SKILLFORGE_CACHE_DIR", "off")
    assert cache_folder("tile-starts", "k") is None
