"""honed.parallel and honed.io.stream: invariances over random sizes, groupings and records."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from honed.io.stream import open_result_stream, read_result_stream
from honed.parallel import ItemFailure, map_chunks, map_items, stack_chunks


def _draw(n: int, seed: np.random.SeedSequence) -> np.ndarray:
    return np.random.default_rng(seed).random(n)


@given(
    n_items=st.integers(1, 400),
    block_size=st.integers(1, 64),
    per_task=st.integers(1, 9),
    seed=st.integers(0, 2**32),
)
def test_result_depends_on_the_block_grid_only(
    n_items: int, block_size: int, per_task: int, seed: int
) -> None:
    one = stack_chunks(map_chunks(_draw, n_items, block_size=block_size, seed=seed))
    grouped = stack_chunks(
        map_chunks(_draw, n_items, block_size=block_size, seed=seed, blocks_per_task=per_task)
    )
    assert one.shape == (n_items,)
    assert one.tobytes() == grouped.tobytes()
    # block i is the i-th child of the root seed, whatever the total number of blocks
    first = _draw(min(block_size, n_items), np.random.SeedSequence(seed).spawn(1)[0])
    assert one[: first.size].tobytes() == first.tobytes()


@given(values=st.lists(st.integers(-50, 50), max_size=60), batch=st.integers(1, 12))
def test_item_maps_keep_order_and_isolate_failures(values: list[int], batch: int) -> None:
    def invert(v: int) -> float:
        return 1.0 / v  # ZeroDivisionError for 0

    out = map_items(invert, values, on_error="record", batch_size=batch)
    assert len(out) == len(values)
    for value, result in zip(values, out, strict=True):
        if value == 0:
            assert isinstance(result, ItemFailure) and result.kind == "ZeroDivisionError"
        else:
            assert result == 1.0 / value


@given(
    records=st.lists(
        st.tuples(st.sampled_from(["a", "b", "c", "d"]), st.booleans(), st.floats(-1e6, 1e6)),
        max_size=20,
    ),
    cut=st.integers(0, 30),
)
def test_stream_resume_state_is_the_newest_record_per_key(
    records: list[tuple[str, bool, float]], cut: int
) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "r.jsonl"
        with open_result_stream(path) as stream:
            for key, failed, value in records:
                stream.write({"file": key, "error": "bad"} if failed else {"file": key, "v": value})
        # a crash in the middle of writing one more line
        with path.open("a") as handle:
            handle.write('{"file": "z", "v": 1'[: cut % 20])
        newest: dict[str, bool] = {}
        for key, failed, _ in records:
            newest[key] = failed
        reopened = open_result_stream(path)
        reopened.close()
        assert reopened.done == {k for k, f in newest.items() if not f}
        assert reopened.failed == {k for k, f in newest.items() if f}
        assert len(read_result_stream(path)) == len(records)
