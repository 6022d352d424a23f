"""The README's Python example runs as written and renders what it promises."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parents[2]


def test_readme_example_runs(tmp_path):
    text = (ROOT / "README.md").read_text()
    code = re.findall(r"```python\n(.*?)```", text, re.S)[0]
    # This checkout's vkrender, whatever the environment has installed.
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert proc.returncode == 0, proc.stderr
    img = np.asarray(Image.open(tmp_path / "out" / "example.png"))
    assert img.shape == (360, 640, 4)
    assert img[..., :3].max() > 200 and len(np.unique(img[..., 0])) > 50
