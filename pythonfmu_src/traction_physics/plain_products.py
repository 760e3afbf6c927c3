"""Small matrix products in one fixed order: each entry the sum over k ascending of the
rounded products, a[0] b[0] first (no fused multiply-add, no reordering).

numpy's ``@`` goes through BLAS, whose kernels fuse multiply-adds and order their sums by
the CPU they run on, so a filter's last bits, and after a refit's golden-section search
more than its last bits (a braking slip's learnt inertia moved by 3e-5 of its range), would
depend on the machine. The slip observer's 3x3 products are written with these instead:
the Python result is the same on every machine, and its C twin (slip_observer.c), which
sums in this order, agrees with it bit for bit (docs/native.md).
"""
from __future__ import annotations


def dot(a, b) -> float:
    """sum_k a[k] b[k], k ascending."""
    total = a[0] * b[0]
    for x, y in zip(a[1:], b[1:]):
        total = total + x * y
    return total


def matvec(A, v) -> list:
    """A v."""
    return [dot(row, v) for row in A]


def vecmat(v, A) -> list:
    """v A (v a row)."""
    return [dot(v, column) for column in zip(*A)]


def matmul(A, B) -> list:
    """A B."""
    columns = list(zip(*B))
    return [[dot(row, column) for column in columns] for row in A]


def sandwich(A, P) -> list:
    """(A P) A^T, the covariance's propagation through A (eq. 3-6)."""
    return matmul(matmul(A, P), [list(row) for row in zip(*A)])


def quadratic(v, P) -> float:
    """(v P) v."""
    return dot(vecmat(v, P), v)
