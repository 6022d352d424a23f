"""Benchmarks, stress runs and the peers they compare with (SPEC §9).

Nothing in the product imports this package: ``vkrender bench`` imports it when run.
"""
