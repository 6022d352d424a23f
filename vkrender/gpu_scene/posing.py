"""Re-posing an uploaded scene: instances the scene replaced since the upload (the same
mesh and material at a new transform, as `vkrender.io.gltf.GltfScene.pose` makes them)
have their records rewritten in the mapped instance buffer, so a recorded frame draws the
new pose on its next submission without re-recording anything."""

from __future__ import annotations

from ..errors import VkRenderError
from .scene_buffers import INSTANCE_DTYPE, SceneBuffers, instance_matrices


def sync_instances(buffers: SceneBuffers) -> int:
    """Rewrite the records of ``buffers.scene``'s replaced instances; how many changed.
    Call it while the GPU does not read the buffer (between submissions). A scene whose
    instance list grew or shrank, or whose instance changed mesh or material, raises
    `VkRenderError`: that frame must be prepared again."""
    scene = buffers.scene
    if len(scene.instances) != len(buffers.recorded):
        raise VkRenderError(
            f"the scene has {len(scene.instances)} instances, {len(buffers.recorded)} when "
            "it was prepared: prepare it again"
        )
    records = None
    changed = 0
    for k, inst in enumerate(scene.instances):
        old = buffers.recorded[k]
        if inst is old:
            continue
        if inst.mesh is not old.mesh or inst.material is not old.material:
            raise VkRenderError(
                f"instance {k} has another mesh or material than when the scene was "
                "prepared (only transforms can change between runs): prepare it again"
            )
        if records is None:
            records = buffers.instances.view(INSTANCE_DTYPE, (len(buffers.recorded),))
        rec = records[buffers.record_of[k]]
        rec["model"], rec["normal_matrix"] = instance_matrices(inst.transform)
        buffers.recorded[k] = inst
        changed += 1
    return changed
