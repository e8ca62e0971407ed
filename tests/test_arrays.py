"""The shared array helpers against NumPy."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from lostmetric.arrays import unique_ints


@given(
    hnp.arrays(
        st.sampled_from([np.int8, np.int32, np.int64, np.uint16, np.uint64]),
        hnp.array_shapes(min_dims=1, max_dims=2, min_side=0, max_side=40),
        elements=st.integers(0, 120),
    )
)
def test_unique_ints_is_numpys_unique(values):
    got = unique_ints(values)
    want = np.unique(values)
    assert got.dtype == want.dtype
    np.testing.assert_array_equal(got, want)


def test_unique_ints_of_nothing_and_of_one():
    assert unique_ints(np.array([], dtype=np.int64)).shape == (0,)
    np.testing.assert_array_equal(unique_ints([7, 7, 7]), [7])
