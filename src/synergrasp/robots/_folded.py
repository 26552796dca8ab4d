"""Constant-folded 3-D algebra for batched kinematics.

A vector is a list of 3 entries and a matrix a list of 3 rows of 3 entries; an entry is either a Python float (the
same for the whole batch) or a (batch,) array. Products and sums skip exact zeros and ones, so the fixed offsets and
axis-aligned joints of a robot cost almost nothing, and the remaining work runs on contiguous (batch,) vectors, which
NumPy does about twice as fast as stacks of 3x3 matrices.
"""

from __future__ import annotations

import numpy as np

from synergrasp.spatial import skew

Entry = float | np.ndarray
Vec = list[Entry]
Mat = list[list[Entry]]

_SNAP = 1e-15


def constant(value: float) -> float:
    """A float constant with round-off around 0 and +-1 snapped, so that folding recognizes it."""
    value = float(value)
    for exact in (0.0, 1.0, -1.0):
        if abs(value - exact) < _SNAP:
            return exact
    return value


def const_vec(v: np.ndarray) -> Vec:
    return [constant(x) for x in v]


def const_mat(M: np.ndarray) -> Mat:
    return [[constant(x) for x in row] for row in M]


def add(a: Entry, b: Entry) -> Entry:
    if isinstance(a, float):
        if a == 0.0:
            return b
        if isinstance(b, float):
            return a + b
    elif isinstance(b, float) and b == 0.0:
        return a
    return a + b


def sub(a: Entry, b: Entry) -> Entry:
    return add(a, neg(b))


def neg(a: Entry) -> Entry:
    return -a


def mul(a: Entry, b: Entry) -> Entry:
    if isinstance(a, float):
        if a == 0.0:
            return 0.0
        if a == 1.0:
            return b
        if a == -1.0:
            return -b
    if isinstance(b, float):
        if b == 0.0:
            return 0.0
        if b == 1.0:
            return a
        if b == -1.0:
            return -a
    return a * b


def dot3(a: Vec, b: Vec) -> Entry:
    return add(add(mul(a[0], b[0]), mul(a[1], b[1])), mul(a[2], b[2]))


def matvec(M: Mat, v: Vec) -> Vec:
    return [dot3(row, v) for row in M]


def matmul(A: Mat, B: Mat) -> Mat:
    columns = [[B[0][j], B[1][j], B[2][j]] for j in range(3)]
    return [[dot3(A[i], columns[j]) for j in range(3)] for i in range(3)]


def vadd(a: Vec, b: Vec) -> Vec:
    return [add(x, y) for x, y in zip(a, b)]


def vsub(a: Vec, b: Vec) -> Vec:
    return [sub(x, y) for x, y in zip(a, b)]


def vscale(a: Vec, s: Entry) -> Vec:
    return [mul(x, s) for x in a]


def cross(a: Vec, b: Vec) -> Vec:
    return [
        sub(mul(a[1], b[2]), mul(a[2], b[1])),
        sub(mul(a[2], b[0]), mul(a[0], b[2])),
        sub(mul(a[0], b[1]), mul(a[1], b[0])),
    ]


def rotation_about(axis: np.ndarray, angle: np.ndarray) -> Mat:
    """Rodrigues rotation by ``angle`` (batch,) [rad] about the constant unit ``axis`` (3,): I + s K + (1 - c) K^2."""
    K = skew([constant(a) for a in axis])
    K2 = K @ K
    s = np.sin(angle)
    one_minus_c = 1.0 - np.cos(angle)
    return [
        [add(add(float(i == j), mul(constant(K[i, j]), s)), mul(constant(K2[i, j]), one_minus_c)) for j in range(3)]
        for i in range(3)
    ]


def materialize_vec(v: Vec, out: np.ndarray) -> np.ndarray:
    """Write a vector into ``out`` of shape (batch, 3) and return it."""
    for i in range(3):
        out[:, i] = v[i]
    return out


def materialize_mat(M: Mat, out: np.ndarray) -> np.ndarray:
    """Write a matrix into ``out`` of shape (batch, 3, 3) and return it."""
    for i in range(3):
        for j in range(3):
            out[:, i, j] = M[i][j]
    return out
