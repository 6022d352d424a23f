"""Benchmark peers: other renderers drawing the same workloads, for comparison (SPEC §9)."""
