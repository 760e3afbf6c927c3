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
    """(A P) A^T for 3x3 A and P, the covariance's propagation through A (eq. 3-6): ``matmul``
    twice, written out (the filter does it every sample; the loops cost five times as much)."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = A
    (p00, p01, p02), (p10, p11, p12), (p20, p21, p22) = P
    m00, m01, m02 = a00 * p00 + a01 * p10 + a02 * p20, a00 * p01 + a01 * p11 + a02 * p21, \
        a00 * p02 + a01 * p12 + a02 * p22
    m10, m11, m12 = a10 * p00 + a11 * p10 + a12 * p20, a10 * p01 + a11 * p11 + a12 * p21, \
        a10 * p02 + a11 * p12 + a12 * p22
    m20, m21, m22 = a20 * p00 + a21 * p10 + a22 * p20, a20 * p01 + a21 * p11 + a22 * p21, \
        a20 * p02 + a21 * p12 + a22 * p22
    return [[m00 * a00 + m01 * a01 + m02 * a02, m00 * a10 + m01 * a11 + m02 * a12, m00 * a20 + m01 * a21 + m02 * a22],
            [m10 * a00 + m11 * a01 + m12 * a02, m10 * a10 + m11 * a11 + m12 * a12, m10 * a20 + m11 * a21 + m12 * a22],
            [m20 * a00 + m21 * a01 + m22 * a02, m20 * a10 + m21 * a11 + m22 * a12, m20 * a20 + m21 * a21 + m22 * a22]]


def quadratic(v, P) -> float:
    """(v P) v."""
    return dot(vecmat(v, P), v)
