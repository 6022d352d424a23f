"""Rendering techniques: forward, deferred, MSAA, cube maps, the sky, the depth pyramid and
occlusion culling. Each adds frame-graph passes (`vkrender.gpu.graph.Pass`) over a prepared
scene and owns the images and pipelines they use."""
