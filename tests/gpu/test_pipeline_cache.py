"""PipelineCache: shared pipelines by key; idle ones beyond the limit are closed, held ones
never (a prepared frame's pipeline must outlive any number of other scenes' pipelines)."""

from __future__ import annotations

from vkrender.gpu.pipelines import PipelineCache


class FakePipeline:
    def __init__(self, key: str) -> None:
        self.key = key
        self.closed = False

    def close(self) -> None:
        self.closed = True


def test_shared_by_key_and_built_once() -> None:
    built: list[FakePipeline] = []
    cache = PipelineCache(lambda k: built.append(FakePipeline(k)) or built[-1], idle=2)
    a1, a2 = cache.acquire("a"), cache.acquire("a")
    assert a1 is a2 and len(built) == 1


def test_idle_pipelines_beyond_the_limit_close_oldest_first() -> None:
    cache = PipelineCache(FakePipeline, idle=2)
    held = cache.acquire("held")
    made = {}
    for k in "abcd":
        made[k] = cache.acquire(k)
        cache.release(k)
    assert [made[k].closed for k in "abcd"] == [True, True, False, False]
    assert not held.closed and len(cache) == 3
    assert cache.acquire("c") is made["c"]  # a kept idle pipeline is reused
    cache.close()
    assert held.closed and made["c"].closed and made["d"].closed and len(cache) == 0
