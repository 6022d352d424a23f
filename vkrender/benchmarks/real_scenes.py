"""The real-scene benchmark: vkrender against pygfx and pyrender on glTF sample models.

``python -m vkrender.benchmarks.real_scenes`` (or ``python -m vkrender.benchmarks.bench
--real-scenes ...``; ``make bench-peers`` sets up the peers' venv and runs it). The sample
models (`vkrender.benchmarks.sample_models`: a textured helmet, a many-node engine) are
written once into ``OUT/models``; each library's program (`vkrender.benchmarks.peers.
vkrender_program`, ``pygfx_program``, ``pyrender_program``) runs in a process of its own,
vkrender's with this Python, the peers' with the peers' venv (``--peers-python``, default
``.venv-peers/bin/python`` beside the package), one after the other for each model and
size, ``--repeats`` times interleaved. Every program loads the file once and renders the
same orbit of cameras (`vkrender.turntable.orbit_camera`, 36 steps) with the same lights,
reading each frame back into numpy (`vkrender.benchmarks.peers.real_scene_loop` times it).

Rows (JSON lines, ``--json``): library, model, size, samples, the median steady frame
(``ms_median``, the median over the repeats of each run's median), the first frame
(``first_frame_s``: load + first image, process-internal) and its parts, and the framing
check of each run's first image against vkrender's at the same model, size and samples
(one sample where vkrender has no row of that count): ``iou_vs_vkrender``, the
intersection over union of the silhouettes (alpha > 0), and ``mean_rgb``, the mean sRGB
colour inside the silhouette. The first images are saved as PNG under ``OUT/images``;
``--picture FILE`` writes one comparison sheet (models × libraries at the first size).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from .peers.child import run_child
from .peers.real_scene_loop import FIRST_IMAGE, RESULT
from .sample_models import MODELS, write_models

LIBRARIES = ("vkrender", "pygfx", "pyrender")
ORBIT_STEPS = 36
_PACKAGE_ROOT = Path(__file__).resolve().parents[2]  # the folder that holds vkrender/
PEERS_PYTHON = _PACKAGE_ROOT / ".venv-peers" / "bin" / "python"
PEERS_HINT = (
    "the peers need their own venv: `make bench-peers` (or python3 -m venv .venv-peers && "
    ".venv-peers/bin/pip install -r vkrender/benchmarks/peers/requirements.txt)"
)


class RealSceneError(RuntimeError):
    """A program of the benchmark failed; the message ends with what it printed."""


def orbit_cameras(bounds: Any, width: int, height: int, steps: int = ORBIT_STEPS) -> list[dict]:
    """The turntable's cameras round ``bounds`` for a ``width`` × ``height`` image, as the
    JSON the programs read."""
    from ..turntable import orbit_camera

    lo, hi = (np.asarray(b, dtype=np.float64) for b in bounds)
    cameras = []
    for k in range(steps):
        c = orbit_camera((lo, hi), k, steps, width / height)
        cameras.append(
            {
                "eye": np.asarray(c.eye).tolist(),
                "target": np.asarray(c.target).tolist(),
                "up": np.asarray(c.up).tolist(),
                "fov_y_deg": float(c.fov_y_deg),
                "near": float(c.near),
                "far": float(c.far),
            }
        )
    return cameras


def silhouette(image: np.ndarray) -> np.ndarray:
    """Where the model covers the image: alpha > 0 of an (H, W, 4) RGBA image."""
    if image.ndim != 3 or image.shape[2] != 4:
        raise ValueError(f"a silhouette needs an (H, W, 4) RGBA image, got shape {image.shape}")
    return np.asarray(image[..., 3] > 0)


def iou(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over union of two boolean masks of one shape (1.0 when both are empty)."""
    if a.shape != b.shape:
        raise ValueError(f"masks of different shapes {a.shape} and {b.shape}")
    union = np.logical_or(a, b).sum()
    return 1.0 if union == 0 else float(np.logical_and(a, b).sum() / union)


def mean_rgb(image: np.ndarray) -> list[float]:
    """The mean sRGB colour (0..255) of the pixels inside the silhouette ([] if none)."""
    mask = silhouette(image)
    if not mask.any():
        return []
    return [round(float(v), 2) for v in image[..., :3][mask].mean(axis=0)]


def program_command(library: str, peers_python: Path) -> list[str]:
    """The command line that starts ``library``'s program (without its options)."""
    if library not in LIBRARIES:
        raise ValueError(f"unknown library {library!r}; choose from {', '.join(LIBRARIES)}")
    python = sys.executable if library == "vkrender" else str(peers_python)
    if library != "vkrender" and not Path(python).exists():
        raise RealSceneError(f"no peers' Python at {python}: {PEERS_HINT}")
    return [python, "-m", f"vkrender.benchmarks.peers.{library}_program"]


def run_program(
    library: str,
    model: Path,
    size: tuple[int, int],
    cameras: Path,
    *,
    samples: int = 1,
    frames: int = 10,
    warmup: int = 3,
    peers_python: Path = PEERS_PYTHON,
    timeout_s: float = 600.0,
) -> tuple[dict[str, Any], np.ndarray]:
    """Run one program in a new process; its result and its first image (H, W, 4)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(_PACKAGE_ROOT), env.get("PYTHONPATH")) if p)
    env.setdefault("PYOPENGL_PLATFORM", "egl")
    with tempfile.TemporaryDirectory(prefix="vkrender-real-") as out:
        cmd = program_command(library, peers_python)
        cmd += ["--model", str(model), "--size", f"{size[0]}x{size[1]}", "--cameras", str(cameras)]
        cmd += ["--frames", str(frames), "--warmup", str(warmup), "--samples", str(samples)]
        cmd += ["--out", out]
        run_child(cmd, env, timeout_s, f"the {library} program", RealSceneError)
        result = json.loads((Path(out) / RESULT).read_text())
        image = np.load(Path(out) / FIRST_IMAGE)
    return result, image


def combine_runs(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """One row from repeated runs of one program: medians over the runs of the steady frame
    and the first frame (with every run's values kept)."""
    first = runs[0]
    row = {k: first[k] for k in ("library", "version", "device", "model", "samples")}
    row["size"] = f"{first['width']}x{first['height']}"
    for key in ("ms_median", "first_frame_s", "load_s", "import_s"):
        row[key] = round(statistics.median(r[key] for r in runs), 4)
    parts = first.get("parts_s", {})
    row["parts_s"] = {k: round(statistics.median(r["parts_s"][k] for r in runs), 4) for k in parts}
    row["ms_min"] = min(r["ms_min"] for r in runs)
    row["frames"] = sum(r["frames"] for r in runs)
    row["runs"] = len(runs)
    row["ms_median_runs"] = [r["ms_median"] for r in runs]
    row["first_frame_s_runs"] = [r["first_frame_s"] for r in runs]
    return row


def framing(row: dict[str, Any], image: np.ndarray, reference: np.ndarray | None) -> None:
    """Add the framing check of ``image`` against vkrender's ``reference`` to ``row``."""
    row["coverage"] = round(float(silhouette(image).mean()), 4)
    row["mean_rgb"] = mean_rgb(image)
    if reference is not None:
        row["iou_vs_vkrender"] = round(iou(silhouette(image), silhouette(reference)), 4)


def ratio_rows(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """vkrender / peer for each peer row: against vkrender's row of the same model, size and
    samples, else its one-sample row (each ratio names both counts)."""
    ours = {(r["model"], r["size"], r["samples"]): r for r in rows if r["library"] == "vkrender"}
    out = []
    for r in rows:
        key = (r["model"], r["size"])
        mine = ours.get((*key, r["samples"])) or ours.get((*key, 1))
        if r["library"] == "vkrender" or mine is None:
            continue
        out.append(
            {
                "model": r["model"],
                "size": r["size"],
                "peer": r["library"],
                "peer_samples": r["samples"],
                "vkrender_samples": mine["samples"],
                "steady_ratio": round(mine["ms_median"] / r["ms_median"], 3),
                "first_frame_ratio": round(mine["first_frame_s"] / r["first_frame_s"], 3),
            }
        )
    return out


def table(rows: list[dict[str, Any]]) -> str:
    """The rows and ratios as a Markdown table (the one in BENCHMARKS.md)."""
    lines = [
        "| model | size | library | samples | ms/frame (median) | first frame s | "
        "IoU vs vkrender | mean sRGB |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        rgb = ", ".join(f"{v:.0f}" for v in r.get("mean_rgb", []))
        lines.append(
            f"| {r['model']} | {r['size']} | {r['library']} | {r['samples']} | "
            f"{r['ms_median']:.1f} | {r['first_frame_s']:.2f} | "
            f"{r.get('iou_vs_vkrender', 1.0):.3f} | {rgb} |"
        )
    lines += ["", "| model | size | vkrender / peer (samples) | steady-state | first frame |"]
    lines.append("|---|---|---|---|---|")
    for q in ratio_rows(rows):
        pair = f"{q['vkrender_samples']} / {q['peer']} {q['peer_samples']}"
        lines.append(
            f"| {q['model']} | {q['size']} | vkrender {pair} | {q['steady_ratio']:.2f}× | "
            f"{q['first_frame_ratio']:.2f}× |"
        )
    lines += ["", "| model | size | library | samples | first frame s | its parts, s |"]
    lines.append("|---|---|---|---|---|---|")
    for r in rows:
        parts = ", ".join(f"{k} {v:.2f}" for k, v in r.get("parts_s", {}).items())
        lines.append(
            f"| {r['model']} | {r['size']} | {r['library']} | {r['samples']} | "
            f"{r['first_frame_s']:.2f} (import {r['import_s']:.2f} before it) | {parts} |"
        )
    return "\n".join(lines)


def cpu_name() -> str:
    """The CPU's model name and the cores this process may use, e.g. "AMD EPYC, 2 cores"."""
    name = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                name = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{name}, {len(os.sched_getaffinity(0))} cores"


def plan(libraries: list[str], samples: list[int]) -> list[tuple[str, int]]:
    """(library, samples) of every program to run: each library at each sample count,
    except pygfx above one (it has no MSAA; its antialiasing is supersampling)."""
    return [(lib, s) for s in samples for lib in libraries if s == 1 or lib != "pygfx"]


def run_benchmark(args: argparse.Namespace, log: Any = print) -> list[dict[str, Any]]:
    """Every model × size × program, ``args.repeats`` times interleaved; the rows."""
    manifest = write_models(args.out / "models")
    (args.out / "images").mkdir(parents=True, exist_ok=True)
    cpu, rows = cpu_name(), []
    for width, height in args.sizes:
        for model in args.models:
            info = manifest["models"][model]
            size = f"{width}x{height}"
            cameras = args.out / f"cameras_{model}_{size}.json"
            cameras.write_text(json.dumps(orbit_cameras(info["bounds"], width, height)))
            load = os.getloadavg()[0]
            runs: dict[tuple[str, int], list[dict[str, Any]]] = {}
            images: dict[tuple[str, int], np.ndarray] = {}
            for _ in range(args.repeats):
                for lib, samples in plan(args.libraries, args.samples):
                    result, image = run_program(
                        lib,
                        args.out / "models" / info["file"],
                        (width, height),
                        cameras,
                        samples=samples,
                        frames=args.frames,
                        warmup=args.warmup,
                        peers_python=args.peers_python,
                    )
                    log(
                        f"{model} {size} {lib} samples={samples}: {result['ms_median']:.1f} ms"
                        f"/frame, first frame {result['first_frame_s']:.2f} s"
                    )
                    runs.setdefault((lib, samples), []).append(result)
                    images.setdefault((lib, samples), image)
            for (lib, samples), results in runs.items():
                row = {"bench": "real-scene", **combine_runs(results), "cpu": cpu}
                row["load_average_1min"] = round(load, 2)
                ref = images.get(("vkrender", samples), images.get(("vkrender", 1)))
                framing(row, images[(lib, samples)], ref)
                _save_png(images[(lib, samples)], args.out / "images" / _image_name(row))
                rows.append(row)
    return rows


def _image_name(row: dict[str, Any]) -> str:
    return f"{row['model']}_{row['size']}_{row['library']}_s{row['samples']}.png"


def _save_png(image: np.ndarray, path: Path) -> None:
    from PIL import Image

    Image.fromarray(np.ascontiguousarray(image), "RGBA").save(path)


def picture(rows: list[dict[str, Any]], images: Path, path: Path, tile: int = 320) -> Path:
    """One sheet of the first images at the rows' first size, each scaled to ``tile`` pixels
    wide: a row per model, a column per (library, samples), labelled, on a grey ground so
    the silhouettes show."""
    from PIL import Image, ImageDraw

    size = rows[0]["size"]
    chosen = [r for r in rows if r["size"] == size]
    models = list(dict.fromkeys(r["model"] for r in chosen))
    columns = list(dict.fromkeys((r["library"], r["samples"]) for r in chosen))
    width, height = (int(v) for v in size.split("x"))
    w, h = tile, round(tile * height / width)
    sheet = Image.new("RGB", (w * len(columns), h * len(models)), (64, 64, 64))
    draw = ImageDraw.Draw(sheet)
    for r in chosen:
        x = w * columns.index((r["library"], r["samples"]))
        y = h * models.index(r["model"])
        image = Image.open(images / _image_name(r)).convert("RGBA")
        image = image.resize((w, h), Image.Resampling.LANCZOS)
        sheet.paste(image, (x, y), image)
        label = f"{r['library']}, {r['samples']} spp"
        if "iou_vs_vkrender" in r and r["library"] != "vkrender":
            label += f", IoU {r['iou_vs_vkrender']:.3f}"
        draw.text((x + 6, y + 6), label, fill=(255, 255, 255))
    path.parent.mkdir(parents=True, exist_ok=True)
    sheet.save(path, optimize=True)
    return path


def build_parser() -> argparse.ArgumentParser:
    from .arguments import _size

    p = argparse.ArgumentParser(
        prog="python -m vkrender.benchmarks.real_scenes",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--models", nargs="+", choices=MODELS, default=list(MODELS))
    p.add_argument("--sizes", nargs="+", type=_size, default=[(640, 480), (1920, 1080)])
    p.add_argument("--libraries", nargs="+", choices=LIBRARIES, default=list(LIBRARIES))
    p.add_argument(
        "--samples",
        nargs="+",
        type=int,
        choices=(1, 4),
        default=[1, 4],
        help="samples a pixel: 1 for all, 4 (MSAA) for vkrender and pyrender (its default)",
    )
    p.add_argument("--frames", type=int, default=10, help="timed frames per run")
    p.add_argument("--warmup", type=int, default=3)
    p.add_argument("--repeats", type=int, default=1, help="runs of each program, interleaved")
    p.add_argument("--peers-python", type=Path, default=PEERS_PYTHON, help=PEERS_HINT)
    p.add_argument("--out", type=Path, default=Path("out/real-scenes"))
    p.add_argument(
        "--device",
        default=None,
        help="vkrender's Vulkan device (index or name), as VKRENDER_DEVICE for its program",
    )
    p.add_argument("--json", type=Path, default=None, help="write the rows as JSON lines")
    p.add_argument("--picture", type=Path, default=None, help="write the comparison sheet")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.device is not None:
        os.environ["VKRENDER_DEVICE"] = str(args.device)
    if args.frames < 1 or args.repeats < 1:
        print("real_scenes: error: --frames and --repeats must be >= 1", file=sys.stderr)
        return 2
    try:
        rows = run_benchmark(args)
    except RealSceneError as exc:
        print(f"real_scenes: error: {exc}", file=sys.stderr)
        return 1
    print(f"\nCPU: {rows[0]['cpu']}\n")
    print(table(rows))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        lines = [*rows, *({"bench": "real-scene-ratio", **q} for q in ratio_rows(rows))]
        args.json.write_text("".join(json.dumps(r) + "\n" for r in lines))
    if args.picture:
        print(f"wrote {picture(rows, args.out / 'images', args.picture)}")
    misframed = misframed_rows(rows)
    if misframed:
        print(f"real_scenes: error: framing differs from vkrender's: {misframed}", file=sys.stderr)
        return 1
    return 0


MIN_IOU = 0.98
"""A peer's silhouette must overlap vkrender's at least this much (measured 1.000 at one
sample a pixel on Mesa 22.3.6, 0.990 with 4x MSAA): below it the rows time different work."""


def misframed_rows(rows: list[dict[str, Any]]) -> list[str]:
    """``library model size`` of every row whose framing IoU is below `MIN_IOU`."""
    return [
        f"{r['library']} {r['model']} {r['size']} (IoU {r['iou_vs_vkrender']:.3f})"
        for r in rows
        if r.get("iou_vs_vkrender", 1.0) < MIN_IOU
    ]


if __name__ == "__main__":
    sys.exit(main())
