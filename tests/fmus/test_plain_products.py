"""plain_products: the slip observer's small products in one fixed order (k ascending, no
fused multiply-add), so its result is the same on every machine and equal to the C twin's."""
import random

from traction_physics import plain_products as plain


def _reference_dot(a, b):
    total = a[0] * b[0]
    for k in range(1, len(a)):
        total = total + a[k] * b[k]
    return total


def test_products_sum_k_ascending_each_product_rounded():
    rng = random.Random(5)
    for _ in range(500):
        A = [[rng.uniform(-3, 3) * 10 ** rng.randint(-6, 6) for _ in range(3)] for _ in range(3)]
        P = [[rng.uniform(-3, 3) * 10 ** rng.randint(-6, 6) for _ in range(3)] for _ in range(3)]
        v = [rng.uniform(-3, 3) for _ in range(3)]
        columns = [[row[j] for row in P] for j in range(3)]
        AP = [[_reference_dot(A[i], columns[j]) for j in range(3)] for i in range(3)]
        expected = [[_reference_dot(AP[i], A[j]) for j in range(3)] for i in range(3)]
        assert plain.sandwich(A, P) == expected == plain.matmul(plain.matmul(A, P), [list(r) for r in zip(*A)])
        assert plain.matvec(P, v) == [_reference_dot(row, v) for row in P]
        assert plain.quadratic(v, P) == _reference_dot([_reference_dot(v, c) for c in columns], v)


def test_a_sum_is_not_fused_or_reordered():
    # 1 + 1e-16 - 1: in order (1 + 1e-16) rounds to 1, so the sum is 0; reordered it would be 1e-16
    assert plain.dot([1.0, 1e-16, -1.0], [1.0, 1.0, 1.0]) == 0.0
    # a fused multiply-add would keep the product's low bits: (1 + 2^-30)^2 - (1 + 2^-29) = 2^-60;
    # rounded first, the product is 1 + 2^-29 and the sum 0
    x = 1.0 + 2.0 ** -30
    assert plain.dot([x, -(1.0 + 2.0 ** -29)], [x, 1.0]) == 0.0
