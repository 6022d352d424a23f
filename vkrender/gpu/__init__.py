"""Thin Vulkan wrappers with explicit ownership; no rendering knowledge."""
