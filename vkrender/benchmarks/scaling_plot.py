"""The scaling sweep's fitted costs and pictures: ``python -m vkrender.benchmarks.scaling_plot
out/scaling.jsonl``.

Reads the rows of ``bench --scaling`` (`vkrender.benchmarks.scaling`), fits a least-squares
line to each series of each axis (ms against thousands of triangles, megapixels, lights,
megapixels of depth: the slope is the cost of one more unit, the intercept the fixed cost,
R² how straight the line is), prints them as a markdown table and draws them
(``--images``: scaling.png, the three axes side by side, and depth_pyramid_scaling.png).
The fit needs numpy only; the pictures need matplotlib (the ``bench`` extra).
"""

from __future__ import annotations

import argparse
import io
import json
import sys
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..io.files import write_atomic

# axis -> (what one unit is, the row's x in those units, the picture's x label)
UNITS: dict[str, tuple[str, Callable[[dict], float], str]] = {
    "triangles": ("1k triangles", lambda r: r["triangles"] / 1e3, "thousands of triangles"),
    "pixels": ("megapixel", lambda r: r["megapixels"], "megapixels"),
    "lights": ("light", lambda r: r["lights"], "point lights"),
    "pyramid": ("megapixel of depth", lambda r: r["megapixels"], "megapixels of depth"),
}
STATS = ("median", "min")  # which of a row's frame times the fits and pictures use
FRAME_AXES = ("triangles", "pixels", "lights")
DPI = 100
SCALING_FIGSIZE = (15.0, 4.6)  # inches: 1500 × 460 pixels at DPI
PYRAMID_FIGSIZE = (7.5, 4.6)  # 750 × 460


@dataclass(frozen=True)
class Fit:
    """y ≈ slope · x + intercept over ``points`` points; r2 is 1 - SS_res / SS_tot."""

    slope: float
    intercept: float
    r2: float
    points: int


def fit_line(x: Iterable[float], y: Iterable[float]) -> Fit:
    """The least-squares line through (x, y) (float64, centred sums)."""
    xs, ys = np.asarray(list(x), dtype=np.float64), np.asarray(list(y), dtype=np.float64)
    if xs.shape != ys.shape or xs.ndim != 1:
        raise ValueError(f"fit_line needs as many x as y, got {xs.shape} and {ys.shape}")
    if len(xs) < 2 or np.ptp(xs) == 0:
        raise ValueError(f"fit_line needs at least two distinct x, got {xs.tolist()}")
    dx, dy = xs - xs.mean(), ys - ys.mean()
    slope = float((dx * dy).sum() / (dx * dx).sum())
    intercept = float(ys.mean() - slope * xs.mean())
    ss_res = float(((ys - (slope * xs + intercept)) ** 2).sum())
    ss_tot = float((dy * dy).sum())
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0
    return Fit(slope, intercept, r2, len(xs))


def series_label(row: dict, axis: str) -> str:
    """The line a row lies on: who drew it and how (vkrender's lights past what a pipeline
    compiles in, read from the light buffer, are a line of their own)."""
    label = f"{row.get('renderer', 'vkrender')} {row['variant']}"
    if axis == "lights" and row.get("renderer") == "vkrender" and not row.get("lights_baked"):
        label += " (buffer lights)"
    return label


def series(
    rows: Iterable[dict], axis: str, stat: str = "median"
) -> dict[str, list[tuple[float, float]]]:
    """Each line of ``axis``: its (x in UNITS[axis], ``stat`` ms) points, by x."""
    if stat not in STATS:
        raise ValueError(f"the statistic must be one of {', '.join(STATS)}, got {stat!r}")
    out: dict[str, list[tuple[float, float]]] = {}
    x_of = UNITS[axis][1]
    for row in rows:
        if axis in row.get("scaling_axes", ()) and f"ms_{stat}" in row:
            out.setdefault(series_label(row, axis), []).append((x_of(row), row[f"ms_{stat}"]))
    return {k: sorted(v) for k, v in out.items()}


def fits(rows: list[dict], stat: str = "median") -> list[tuple[str, str, Fit]]:
    """(axis, line, fit) of every line with two distinct x or more."""
    out = []
    for axis in UNITS:
        for label, pts in series(rows, axis, stat).items():
            if len({x for x, _ in pts}) >= 2:
                out.append((axis, label, fit_line(*zip(*pts, strict=True))))
    return out


def fit_table(rows: list[dict], stat: str = "median") -> str:
    """The fitted costs (of each row's ``stat`` frame time) as a markdown table."""
    lines = [
        f"| axis | renderer, variant | ms per unit ({stat}) | fixed ms (intercept) | R² | points |",
        "|---|---|---|---|---|---|",
    ]
    for axis, label, f in fits(rows, stat):
        unit = UNITS[axis][0]
        lines.append(
            f"| {axis} | {label} | {f.slope:.3g} per {unit} | {f.intercept:.1f} | "
            f"{f.r2:.3f} | {f.points} |"
        )
    return "\n".join(lines)


def _title(rows: list[dict], what: str, note: str) -> str:
    cpus = sorted({r["cpu"] for r in rows if "cpu" in r})
    return f"{what}: {', '.join(cpus) or 'CPU unknown'}" + (f" ({note})" if note else "")


def _draw(ax: Any, rows: list[dict], axis: str, stat: str, log: bool = False) -> None:
    """One axis's lines: the measured points and the fitted line through them."""
    lines = series(rows, axis, stat)
    for label, pts in lines.items():
        xs, ys = (np.array(v) for v in zip(*pts, strict=True))
        (dots,) = ax.plot(xs, ys, "o", label=label)
        if len(set(xs.tolist())) >= 2:
            f = fit_line(xs, ys)
            grid = (np.geomspace if log else np.linspace)(xs.min(), xs.max(), 50)
            fitted = f.slope * grid + f.intercept
            keep = fitted > 0 if log else slice(None)  # a log axis shows no line below 0
            ax.plot(grid[keep], fitted[keep], "--", color=dots.get_color())
    ax.set_xlabel(UNITS[axis][2])
    ax.set_ylabel(f"{stat} ms (dashed: the least-squares line)")
    if log:
        ax.set_xscale("log")
        ax.set_yscale("log")
    ax.grid(True, alpha=0.3)
    if lines:
        ax.legend(fontsize=7)
    else:
        ax.text(0.5, 0.5, "no rows", ha="center", transform=ax.transAxes)


def _save(fig: Any, path: Path) -> Path:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI)
    return write_atomic(path, lambda f: f.write(buf.getvalue()))


def plot_scaling(rows: list[dict], path: Path, note: str = "", stat: str = "median") -> Path:
    """Frame time against triangles, pixels and lights, side by side, as a PNG of
    SCALING_FIGSIZE × DPI pixels."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=SCALING_FIGSIZE)
    for ax, axis in zip(fig.subplots(1, 3), FRAME_AXES, strict=True):
        _draw(ax, rows, axis, stat)
        ax.set_title(f"frame time against {axis}")
    fig.suptitle(_title(rows, "spheres-1080p, one variable at a time", note), fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def plot_pyramid(rows: list[dict], path: Path, note: str = "", stat: str = "median") -> Path:
    """The depth pyramid's time against its size (log-log), as a PNG of PYRAMID_FIGSIZE ×
    DPI pixels."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=PYRAMID_FIGSIZE)
    ax = fig.subplots()
    _draw(ax, rows, "pyramid", stat, log=True)
    ax.set_title(_title(rows, "min/max depth pyramid", note), fontsize=9)
    fig.tight_layout()
    return _save(fig, path)


def read_rows(paths: Iterable[Path]) -> list[dict]:
    """The JSON rows of ``bench --scaling --json`` files."""
    rows = []
    for path in paths:
        for n, line in enumerate(Path(path).read_text().splitlines(), 1):
            if line.strip():
                try:
                    rows.append(json.loads(line))
                except json.JSONDecodeError as exc:
                    raise ValueError(f"{path}:{n} is no JSON row ({exc.msg})") from None
    return rows


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m vkrender.benchmarks.scaling_plot", description=__doc__
    )
    p.add_argument("rows", type=Path, nargs="+", help="JSON lines of bench --scaling --json")
    p.add_argument("--images", type=Path, default=Path("docs/images"), help="folder of the PNGs")
    p.add_argument("--note", default="", help="said in each picture's title, e.g. 'under load'")
    p.add_argument(
        "--stat",
        choices=STATS,
        default="median",
        help="each row's frame time to fit and draw: its median (default) or, on a machine "
        "shared with other work, its fastest frame",
    )
    args = p.parse_args(argv)
    try:
        rows = read_rows(args.rows)
    except (OSError, ValueError) as exc:
        print(f"scaling_plot: error: {exc}", file=sys.stderr)
        return 2
    plot_scaling(rows, args.images / "scaling.png", args.note, args.stat)
    plot_pyramid(rows, args.images / "depth_pyramid_scaling.png", args.note, args.stat)
    print(fit_table(rows, args.stat))
    return 0


if __name__ == "__main__":
    sys.exit(main())
