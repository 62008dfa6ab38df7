"""Small dense linear algebra in kernel form (telesurg.kernel), for the task-space laws (MODELS.md 8).

The laws solve, each physics step, an n x n system with the mass matrix and a 6 x 6 one with the
task-space inertia. They run inside the native ``mjcb_control`` and, bit for bit the same, as plain
Python over a list: neither LAPACK nor NumPy can be called there (NumPy's routines would not give
the python engine's bits), so this is the textbook Cholesky-Banachiewicz factorization and its two
triangular solves (Golub and Van Loan, Matrix Computations, 4th ed., Algorithm 4.2.1), checked
against numpy.linalg in tests/test_task_space.py. Matrices are row-major blocks ``A[a + i n + j]``.
"""

from __future__ import annotations

import math

from telesurg.kernel import kernel


@kernel
def cholesky(A, a, n):
    """A = L L^T in place: L in the lower triangle of A[a:a+n*n] (the upper is left as it was).

    Returns 0.0, or the index + 1 of the first pivot that is not positive (A not positive definite).
    """
    for j in range(n):
        d = A[a + j * n + j]
        for k in range(j):
            d -= A[a + j * n + k] * A[a + j * n + k]
        if not d > 0.0:
            return float(j + 1)
        d = math.sqrt(d)
        A[a + j * n + j] = d
        for i in range(j + 1, n):
            s = A[a + i * n + j]
            for k in range(j):
                s -= A[a + i * n + k] * A[a + j * n + k]
            A[a + i * n + j] = s / d
    return 0.0


@kernel
def cholesky_solve(F, f, n, B, b):
    """x = (L L^T)^-1 B[b:b+n] in place, L the factor :func:`cholesky` left in F[f:]."""
    for i in range(n):
        s = B[b + i]
        for k in range(i):
            s -= F[f + i * n + k] * B[b + k]
        B[b + i] = s / F[f + i * n + i]
    for i in range(n - 1, -1, -1):
        s = B[b + i]
        for k in range(i + 1, n):
            s -= F[f + k * n + i] * B[b + k]
        B[b + i] = s / F[f + i * n + i]
