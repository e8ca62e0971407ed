"""How much of FCM's centre product the subnormal weights cost, on the default dataset.

Usage::

    .venv/bin/python benchmarks/fcm_subnormal_weights.py [--signature blue] [--sizes 21,68,222]

Near m = 1 some weights ``u^m`` of the centre update ``um^T X`` are subnormal float32 numbers,
which the CPU multiplies many times slower. For each N, one default fit (``random_state=0``, one
BLAS thread) with the module's `_centres` wrapped: each iteration's product is also computed with
the subnormal weights set to zero, and the script prints the subnormal and non-zero shares of the
weights, the time of both products over the fit, and in how many iterations the two centres
were bit-identical. Nothing of the fit itself changes.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
from threadpoolctl import threadpool_limits

from lostmetric.benchmark.datasets import resolve_dataset
from lostmetric.benchmark.evaluate import load_dataset, signatures_of
from lostmetric.perception import fcm


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--signature", default="blue")
    p.add_argument("--sizes", default="21,68,222")
    args = p.parse_args()
    warnings.simplefilter("ignore")
    X = signatures_of(load_dataset(resolve_dataset("essex-lab").path).train, args.signature)[0]
    real = fcm._centres
    rows: list[tuple[float, float, float, float, bool]] = []
    tiny = np.finfo(X.dtype).tiny

    def centres(X, um, colsum=None):
        t = time.perf_counter()
        out = real(X, um, colsum)
        as_is = time.perf_counter() - t
        flushed = np.where(um < tiny, um.dtype.type(0), um)
        t = time.perf_counter()
        other = real(X, flushed, colsum)
        zeroed = time.perf_counter() - t
        subnormal = np.count_nonzero((um > 0) & (um < tiny)) / um.size
        rows.append(
            (
                subnormal,
                np.count_nonzero(um) / um.size,
                as_is,
                zeroed,
                bool(np.array_equal(out, other)),
            )
        )
        return out

    fcm._centres = centres
    with threadpool_limits(1):
        for n in (int(s) for s in args.sizes.split(",")):
            rows.clear()
            fcm.FuzzyCMeans(n_classes=n, random_state=0).fit(X)
            sub, nonzero, as_is, zeroed, same = (np.array(c) for c in zip(*rows, strict=True))
            print(
                f"N={n}: weights subnormal {sub.mean():.2%}, non-zero {nonzero.mean():.2%}; "
                f"centre products {as_is.sum():.2f} s, {zeroed.sum():.2f} s with the subnormal "
                f"weights zero; centres identical in {int(same.sum())} of {len(rows)} iterations"
            )


if __name__ == "__main__":
    main()
