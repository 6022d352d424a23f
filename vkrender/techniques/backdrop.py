"""The render pass of what draws over a technique's finished targets (`backdrop_targets`:
its ``color`` where it has one, ``linear`` and ``depth``): colour and linear radiance kept,
the depth tested read-only, at the targets' sample count. The sky and the points and lines
draw through it."""

from __future__ import annotations

from collections.abc import Mapping

from ..gpu.device import Device
from ..gpu.formats import FormatInfo
from ..gpu.memory import Image
from ..gpu.ownership import Owner
from ..gpu.renderpass import Attachment, Framebuffer, RenderPass
from .forward import DEPTH_FORMAT, LINEAR_FORMAT


def backdrop_framebuffer(
    owner: Owner, device: Device, targets: Mapping[str, Image], output: FormatInfo
) -> Framebuffer:
    """A framebuffer over ``targets`` and its render pass, both owned by ``owner``."""
    linear = targets["linear"]
    n = linear.samples
    render_pass = owner.own(
        RenderPass(
            device,
            colors=[
                Attachment("color", output.vk_format, load="keep") if "color" in targets else None,
                Attachment("linear", LINEAR_FORMAT, then="sample", load="keep", samples=n),
            ],
            depth=Attachment(
                "depth", DEPTH_FORMAT, then="sample", load="keep", read_only=True, samples=n
            ),
        )
    )
    return owner.own(
        Framebuffer(
            render_pass,
            linear.width,
            linear.height,
            borrow={a.name: targets[a.name] for a in render_pass.attachments},
        )
    )
