"""How well the tile task's colour detector (``tasks/tile/detector.py``) finds the tile and the target cell.

Against the ground truth a demonstration dataset records (``tile_px``, ``cell_px``), per view:

- tile, rest frames: every frame with the tile installed (stroke ``rest``), what the paper's judge sees in a
  translated final frame;
- tile, in view: every frame whose true tile centre lies inside the image (partly hidden ones included);
- cell, first frames: the target context's first frame, the tile still on its stand;
- false: a detection where there is nothing to find: the tile in frames where its centre is out of the image,
  the cell in the last frame (the tile fills it), and both in a uniform grey image.

Found is the share of frames with a detection; errors are pixels between its centre and the truth, over the
detections; ``far`` counts detections more than ``--far`` px off (something else taken for it). Run:

    MUJOCO_GL=egl python benchmarks/detector_accuracy.py [DATASET] [--n 20] [--seed 0] [--root /tmp/det] [--json]
        [--pictures misses.png]

Without DATASET it films ``--n`` demonstrations first (``skillforge demos``, ~5-10 s each) under ``--root``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np


def film(n: int, seed: int, root: Path) -> Path:
    """A new dataset of ``n`` tile demonstrations (both views, no MP4s), made in this process."""
    from skillforge.config import compose
    from skillforge.demos.generate import DemosConfig, generate
    from skillforge.env_factory import EnvFactory
    from skillforge.plugin_manager import load_plugins

    plugins = load_plugins()
    config = compose(plugins.registry, ["task=tile"], need_learner=False).to_dict()
    options = DemosConfig(n=n, validation=0, seed=seed, workers=0, viewing_size=0, progress=False)
    return generate(EnvFactory(config, plugins=plugins), "tile", options, root)


def _inside(px: np.ndarray, size: int) -> bool:
    return bool(0.0 <= px[0] < size and 0.0 <= px[1] < size)


def _summary(errors: list[float], frames: int, far: float) -> dict[str, Any]:
    e = np.asarray(errors, dtype=float)
    return {"frames": frames, "found": len(e) / frames if frames else float("nan"),
            "median_px": float(np.median(e)) if len(e) else float("nan"),
            "p95_px": float(np.percentile(e, 95)) if len(e) else float("nan"),
            "max_px": float(e.max()) if len(e) else float("nan"), "far": int((e > far).sum())}


def measure(path: Path, far: float = 4.0) -> tuple[dict[str, dict[str, Any]], list[dict[str, Any]]]:
    """The table (``"<view> <set>"`` -> summary) and every miss or far detection (for pictures)."""
    from skillforge.demos.dataset import open_dataset
    from skillforge.tasks.tile.detector import detect_cell, detect_tile

    ds = open_dataset(path)
    size = int(ds.header["image_size"])
    table: dict[str, dict[str, Any]] = {}
    misses: list[dict[str, Any]] = []
    for view in ds.views:
        sets: dict[str, list[float]] = {"tile, rest frames": [], "tile, in view": [], "cell, first frames": []}
        counts = dict.fromkeys(sets, 0)
        false = {"tile, out of view": [0, 0], "cell, last frame": [0, 0]}
        for demo in ds.ids:
            images, truth = ds.images(demo, view), ds.truth(demo)
            tile_px, cell_px = np.asarray(truth["tile_px"][view]), np.asarray(truth["cell_px"][view])
            for k, image in enumerate(images):
                tile = detect_tile(image)
                chosen = ["tile, in view"] if _inside(tile_px[k], size) else []
                chosen += ["tile, rest frames"] if truth["stroke"][k] == "rest" else []
                if not chosen:
                    false["tile, out of view"][0] += 1
                    false["tile, out of view"][1] += tile is not None
                for name in chosen:
                    counts[name] += 1
                    error = None if tile is None else float(np.hypot(*(np.asarray(tile.center) - tile_px[k])))
                    if error is not None:
                        sets[name].append(error)
                    if error is None or error > far:
                        misses.append({"view": view, "demo": demo, "frame": k, "set": name, "error": error})
            cell = detect_cell(images[0])
            counts["cell, first frames"] += 1
            error = None if cell is None else float(np.hypot(*(np.asarray(cell.center) - cell_px)))
            if error is not None:
                sets["cell, first frames"].append(error)
            if error is None or error > far:
                misses.append({"view": view, "demo": demo, "frame": 0, "set": "cell, first frames", "error": error})
            false["cell, last frame"][0] += 1
            false["cell, last frame"][1] += detect_cell(images[-1]) is not None
        for name, errors in sets.items():
            table[f"{view} {name}"] = _summary(errors, counts[name], far)
        for name, (frames, found) in false.items():
            table[f"{view} false: {name}"] = {"frames": frames, "found": found / frames if frames else float("nan")}
    grey = np.full((size, size, 3), 128, np.uint8)
    table["false: grey image"] = {"frames": 1, "found": float(detect_tile(grey) is not None
                                                               or detect_cell(grey) is not None)}
    return table, misses


def picture(path: Path, misses: list[dict[str, Any]], out: Path, limit: int = 24) -> None:
    """The misses drawn as the paper's Fig. 6 (tile red, cell green), in rows of six."""
    import cv2

    from skillforge.demos.dataset import open_dataset
    from skillforge.tasks.tile.detector import detect_cell, detect_tile, draw_detections

    ds = open_dataset(path)
    tiles = []
    for miss in misses[:limit]:
        image = ds.images(miss["demo"], miss["view"])[miss["frame"]]
        tiles.append(draw_detections(image, detect_tile(image), detect_cell(image)))
    if not tiles:
        return
    tiles += [np.zeros_like(tiles[0])] * (-len(tiles) % 6)
    rows = [np.concatenate(tiles[k:k + 6], axis=1) for k in range(0, len(tiles), 6)]
    cv2.imwrite(str(out), cv2.cvtColor(np.concatenate(rows, axis=0), cv2.COLOR_RGB2BGR))


def _print(table: dict[str, dict[str, Any]]) -> None:
    print(f"{'view / set':36} {'frames':>6} {'found':>7} {'median':>7} {'p95':>6} {'max':>6} {'far':>4}")
    for name, row in table.items():
        if "median_px" in row:
            print(f"{name:36} {row['frames']:6d} {row['found']:7.1%} {row['median_px']:7.2f} {row['p95_px']:6.2f} "
                  f"{row['max_px']:6.2f} {row['far']:4d}")
        else:
            print(f"{name:36} {row['frames']:6d} {row['found']:7.1%}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dataset", nargs="?", type=Path, help="a tile dataset directory (default: film one)")
    parser.add_argument("--n", type=int, default=20, help="demonstrations to film when no dataset is given")
    parser.add_argument("--seed", type=int, default=0, help="the filmed dataset's seed")
    parser.add_argument("--root", type=Path, default=Path("/tmp/detector_accuracy"), help="where to film it")
    parser.add_argument("--far", type=float, default=4.0, help="a detection this many px off counts as far")
    parser.add_argument("--pictures", type=Path, help="write the misses and far detections, drawn, to this PNG")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    path = args.dataset or film(args.n, args.seed, args.root)
    table, misses = measure(path, args.far)
    if args.pictures:
        picture(path, misses, args.pictures)
    if args.json:
        print(json.dumps({"dataset": str(path), "table": table, "misses": misses}, indent=1))
        return
    print(f"dataset: {path}")
    _print(table)
    for miss in misses:
        error = "not found" if miss["error"] is None else f"{miss['error']:.1f} px off"
        print(f"  miss: {miss['view']} {miss['demo']} frame {miss['frame']} ({miss['set']}): {error}")


if __name__ == "__main__":
    main()
