"""Rendering a batch's shots in one process: one `Renderer` per settings, one prepared
scene at a time, each frame encoded to the bytes of its files.

A `FrameWorker` is what each Ray actor of `vkrender.batch.pools` holds, and what
``--workers 1`` runs in the driver's own process, so both paths render the same way. It
keeps the scene it last prepared and moves only the camera between that scene's views
(`PreparedFrame.set_camera`); a scene with transparent instances is prepared again for
each view, since the renderer sorts them back to front for the camera it was prepared
with, and a frame must not depend on which view a worker happened to render before it.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

import numpy as np

from .. import turntable
from ..ao import AO
from ..frame import Frame
from ..gpu.ownership import Owner
from ..io.files import IMAGE_TYPES
from ..io.images import display_rgba8, to_rgba8
from ..io.scene_sources import Loaded
from ..options import OutputFormat
from ..prepared import PreparedFrame
from ..renderer import Renderer
from ..scene.camera import Camera
from .jobs import Settings, Shot

KEPT_RENDERERS = 2
"""Renderers a worker keeps open (one per size and output settings): a job with two sizes
interleaved by scene does not reopen a device per scene."""


@dataclass
class Encoded:
    """One file of a rendered shot: its name under the output folder, bytes and SHA-256."""

    file: str
    data: bytes
    sha256: str

    def write(self, f: IO[bytes]) -> None:
        f.write(self.data)


@dataclass
class Rendered:
    """A rendered shot: its files and where the time went (seconds): ``open`` (the
    renderer's device and pipelines, on the shot that opened it), ``prepare`` (upload and
    recording, only on the shot that prepared its scene), ``render`` (submit and wait),
    ``readback`` (copy out of mapped memory) and ``encode``."""

    shot: Shot
    files: list[Encoded]
    seconds: dict[str, float] = field(default_factory=dict)
    worker: int = 0


def encode(
    frame: Frame,
    file: str,
    output_format: OutputFormat,
    aovs: tuple[str, ...] = (),
    camera: Camera | None = None,
) -> bytes:
    """The bytes ``Frame.save`` would write for ``file``: PNG / JPEG of the display image,
    OpenEXR (half) or NumPy of the linear radiance; an ``.exr`` with ``aovs`` holds their
    layers too, ``<view>.<aov>.npy`` one AOV and ``<view>.camera.json`` ``camera``
    (`vkrender.io.aov_files`)."""
    from PIL import Image as PILImage

    from ..io import aov_files

    suffix = Path(file).suffix.lower()
    parts = Path(file).name.split(".")
    if suffix == ".json":
        if camera is None:
            raise ValueError(f"{file}: no camera to write")
        record = aov_files.camera_record(camera, frame.width, frame.height)
        return (json.dumps(record, indent=1) + "\n").encode()
    if suffix == ".npy" and len(parts) > 2 and parts[-2] in aov_files.EXR_CHANNELS:
        out = io.BytesIO()
        np.save(out, aov_files.aov_arrays(frame, (parts[-2],))[parts[-2]], allow_pickle=False)
        return out.getvalue()
    if suffix == ".exr" and aovs:
        with tempfile.TemporaryDirectory(prefix="vkrender-exr-") as folder:
            path = Path(folder) / "frame.exr"
            aov_files.save_layered_exr(frame, aov_files.aov_arrays(frame, aovs), path)
            return path.read_bytes()
    if suffix in IMAGE_TYPES:
        kind = IMAGE_TYPES[suffix]
        image = PILImage.fromarray(to_rgba8(display_rgba8(frame.color, output_format)), "RGBA")
        out = io.BytesIO()
        if kind == "JPEG":
            image.convert("RGB").save(out, format=kind, quality=95)
        else:
            image.save(out, format=kind)
        return out.getvalue()
    if frame.linear is None:
        raise ValueError(f"{file}: the frame was read back without its linear image")
    if suffix == ".npy":
        out = io.BytesIO()
        np.save(out, frame.linear, allow_pickle=False)
        return out.getvalue()
    from ..io import linear_files

    with tempfile.TemporaryDirectory(prefix="vkrender-exr-") as folder:
        path = Path(folder) / "frame.exr"
        linear_files.save_exr(frame.linear, path)  # the OpenEXR library writes to a path
        return path.read_bytes()


class FrameWorker(Owner):
    """Renders shots; owns its renderers and the prepared scene (``close`` frees them).

    Both come and go while it works (the oldest renderer closed for a new one, the
    prepared scene for the next): what is open at close is released by one undo step."""

    def __init__(self, device: str | int | None = None, validation: bool | None = None) -> None:
        self.device = device
        self.validation = validation
        self.renderers: dict[Settings, Renderer] = {}
        self.prepared: PreparedFrame | None = None
        self.prepared_key: tuple[object, ...] | None = None
        self.frame: Frame | None = None
        self.bounds: tuple[str, turntable.Bounds] | None = None
        self.defer(self._close_open)

    def renderer(self, settings: Settings) -> Renderer:
        """The open renderer of ``settings``, made (and the oldest closed) as needed."""
        if settings in self.renderers:
            return self.renderers[settings]
        while len(self.renderers) >= KEPT_RENDERERS:
            oldest = next(iter(self.renderers))
            if self.prepared is not None and self.prepared.renderer is self.renderers[oldest]:
                self._drop_prepared()
            self.renderers.pop(oldest).close()
        self.renderers[settings] = Renderer(
            settings.width,
            settings.height,
            output_format=settings.output_format,
            device=self.device,
            validation=self.validation,
            tonemap=settings.tonemap,
            exposure=settings.exposure,
            msaa=settings.msaa,
            background=settings.background,
            ambient_occlusion=None
            if settings.ambient_occlusion is None
            else AO(settings.ambient_occlusion),
        )
        return self.renderers[settings]

    def camera(self, shot: Shot, scene_key: str, loaded: Loaded) -> Camera:
        """The camera of ``shot``'s view of ``loaded`` at its settings' aspect. An orbit
        needs the scene's bounds, a pass over every vertex (40 ms for spheres-1080p's
        577,538 triangles), so they are kept for the scene ``scene_key``."""
        view = shot.view
        if view.camera is not None:
            return view.camera
        if view.orbit is None:
            return loaded.camera
        if self.bounds is None or self.bounds[0] != scene_key:
            self.bounds = (scene_key, turntable.scene_bounds(loaded.scene))
        k, count = view.orbit
        aspect = shot.settings.width / shot.settings.height
        return turntable.orbit_camera(self.bounds[1], k, count, aspect)

    def _drop_prepared(self) -> None:
        if self.prepared is not None:
            self.prepared.close()
        self.prepared, self.prepared_key, self.frame = None, None, None

    def render(self, scene_key: str, loaded: Loaded, shots: list[Shot]) -> list[Rendered]:
        """Render ``shots`` (all of the scene ``loaded``, known as ``scene_key``) and
        encode their files; a validation message of the layer raises."""
        results = []
        for shot in shots:
            t0 = time.perf_counter()
            renderer = self.renderer(shot.settings)
            seconds = {"open": time.perf_counter() - t0, "prepare": 0.0}
            t0 = time.perf_counter()
            camera = self.camera(shot, scene_key, loaded)
            key = (scene_key, shot.settings, shot.options)
            if (
                self.prepared is None
                or self.prepared_key != key
                or self.prepared.buffers.transparent
            ):
                self._drop_prepared()
                self.prepared = renderer.prepare(loaded.scene, camera, shot.options)
                self.prepared_key = key
                seconds["prepare"] = time.perf_counter() - t0
            else:
                self.prepared.set_camera(camera)
            t1 = time.perf_counter()
            self.prepared.run()
            t2 = time.perf_counter()
            self.frame = self.prepared.frame(self.frame)
            t3 = time.perf_counter()
            files = []
            for file in shot.files:
                data = encode(self.frame, file, shot.settings.output_format, shot.aovs, camera)
                files.append(Encoded(file, data, hashlib.sha256(data).hexdigest()))
            t4 = time.perf_counter()
            seconds.update(render=t2 - t1, readback=t3 - t2, encode=t4 - t3)
            results.append(Rendered(shot, files, seconds, os.getpid()))
        for renderer in self.renderers.values():
            renderer.device.check_validation()
        return results

    def _close_open(self) -> None:
        """Close the prepared scene, then the renderers (the reverse of making them)."""
        self._drop_prepared()
        while self.renderers:
            self.renderers.popitem()[1].close()
