"""The streamed checkpoint writer against the one-shot MessagePack encoding it replaces."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from flocke import checkpoint

_DTYPES = st.sampled_from(["<f8", "<f4", "<i4", "<i8", "|u1", "|b1", "<u2", ">f8"])
_ARRAYS = _DTYPES.flatmap(
    lambda d: hnp.arrays(np.dtype(d), hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=9))
)
_LEAVES = (
    st.none()
    | st.booleans()
    | st.integers(-(2**90), 2**90)
    | st.floats(allow_nan=False)
    | st.text(max_size=8)
    | st.binary(max_size=20)
    | _ARRAYS
    | st.builds(np.float64, st.floats(allow_nan=False))
    | st.builds(np.int32, st.integers(-(2**31), 2**31 - 1))
)
_STATES = st.dictionaries(
    st.text(max_size=6),
    st.recursive(
        _LEAVES,
        lambda inner: (
            st.lists(inner, max_size=4)
            | st.tuples(inner, inner)
            | st.dictionaries(st.text(max_size=4), inner, max_size=4)
        ),
        max_leaves=12,
    ),
    max_size=6,
)


@settings(max_examples=300, deadline=None)
@given(_STATES)
def test_streamed_bytes_equal_the_one_shot_encoding(state):
    blob = checkpoint.encode(state)
    assert blob == checkpoint.encode_in_one_piece(state)
    back = checkpoint.decode(blob)
    assert checkpoint.encode(back) == blob


@pytest.mark.parametrize("n", [0, 1, 2, 3, 4, 8, 15, 16, 17, 200, 255, 256, 257, 65535, 65536, 70001])
def test_every_extension_and_binary_header_size(n):
    # the array's bytes cross each MessagePack length class (fixext, ext 8/16/32, bin 8/16/32)
    for dtype in (np.uint8, np.float64):
        a = np.arange(n, dtype=dtype) % 251
        state = {"a": a, "lst": [a[: n // 2], {"b": a[::2]}]}
        assert checkpoint.encode(state) == checkpoint.encode_in_one_piece(state)


def test_saved_file_is_the_encoding_and_loads_bit_for_bit(tmp_path):
    rng = np.random.default_rng(3)
    state = {"step": 7, "w": rng.standard_normal((300, 40)).astype(np.float32), "t": (1, "x"), "big": 2**70}
    state["view"] = state["w"][:, ::3]  # a non-contiguous view is written as its contiguous copy
    path = tmp_path / "c.msgpack"
    checkpoint.save(path, state)
    assert path.read_bytes() == checkpoint.encode(state) == checkpoint.encode_in_one_piece(state)
    back = checkpoint.load(path)
    assert np.array_equal(back["w"], state["w"]) and back["w"].dtype == np.float32
    assert np.array_equal(back["view"], state["view"]) and back["big"] == 2**70 and back["t"] == (1, "x")


def test_an_unstorable_value_leaves_no_file(tmp_path):
    path = tmp_path / "c.msgpack"
    with pytest.raises(TypeError, match="cannot checkpoint"):
        checkpoint.save(path, {"step": 1, "w": np.zeros(1000), "bad": object()})
    assert list(tmp_path.iterdir()) == []
