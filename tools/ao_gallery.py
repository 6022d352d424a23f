"""The ambient-occlusion gallery sheet: the ray-cast reference, GTAO, SSAO and their
differences on the three test scenes of tests/techniques/test_ambient_occlusion.py, with the
metrics.

Run from a checkout (it uses the test references):
    python tools/ao_gallery.py out/gallery/ambient_occlusion.png
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "tests"), str(ROOT / "tests" / "techniques"), str(ROOT)]

import test_ambient_occlusion as scenes  # noqa: E402

from vkrender import AO  # noqa: E402
from vkrender.app.gallery import ao_sheet  # noqa: E402


def main(out: Path, size: tuple[int, int] = (320, 180)) -> None:
    """Render each scene at ``size`` with both methods (their defaults but multi-bounce,
    which does not touch frame.ao) and print MAE and correlation against the reference on
    every pixel the reference compares (edges excluded)."""
    rows = []
    for name, (scene_fn, _) in scenes.SCENES.items():
        ref, mask = scenes.reference_ao(scene_fn, size, stride=1)
        scene, camera, _, _ = scene_fn()
        images = []
        for method in ("gtao", "ssao"):
            ao = scenes.render_ao(scene, camera, AO(method, radius=scenes.RADIUS), size)
            mae, corr = scenes.metrics(ao, ref, mask)
            print(f"{name:<16} {method}: MAE {mae:.4f}  correlation {corr:.4f}")
            images.append(np.where(mask, ao, np.nan))
        rows.append((name, ref, images[0], images[1]))
    for r in scenes._RENDERERS.values():
        r.close()
    out.parent.mkdir(parents=True, exist_ok=True)
    ao_sheet(rows).save(out)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "out/gallery/ambient_occlusion.png"))
