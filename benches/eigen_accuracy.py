"""Accuracy of the slowest bending eigenvalues, band (``eigenvalues(n_modes=4)``) and dense
(``eigenvalues``), against an extended-precision oracle: Newton's method in x87 80-bit long
double on the same assembled matrices, started from the band values (more accurate than
any double-precision solver on this ill-conditioned pencil). Prints the largest relative
error of each per mesh and speed.

    python benches/eigen_accuracy.py 10 20 50 100
"""
import numpy as np, pipeflow as pf, sys

def lu_solve(A, b):
    A = A.copy(); b = b.copy(); n = len(b)
    for k in range(n):
        p = k + int(np.argmax(np.abs(A[k:, k])))
        if p != k:
            A[[k, p]] = A[[p, k]]; b[[k, p]] = b[[p, k]]
        f = A[k+1:, k] / A[k, k]
        A[k+1:, k:] -= np.outer(f, A[k, k:])
        b[k+1:] -= f * b[k]
    x = np.zeros_like(b)
    for k in range(n-1, -1, -1):
        x[k] = (b[k] - A[k, k+1:] @ x[k+1:]) / A[k, k]
    return x

def refine(M, C, K, lam, x):
    L = np.clongdouble
    lam = L(lam); x = x.astype(L)
    c = x / (x.conj() @ x)
    for _ in range(8):
        P = lam*lam*M + lam*C + K
        u = lu_solve(P, (2*lam*M + C) @ x)
        d = c.conj() @ u
        step = 1/d
        lam = lam - step
        x = u / d
        if abs(step) < 1e-17*abs(lam): break
    return lam

for n in [int(a) for a in sys.argv[1:]] or [20, 50, 100]:
    pipe = pf.Pipe.lin_tsai_1997(n_elements=n)
    for v in (0.0, 22.0):
        M, C, K = pf.global_matrices(pipe, v, formulation="paper")
        keep = [i for i in range(M.shape[0]) if i % 3]
        M, C, K = (np.asarray(X[np.ix_(keep, keep)], dtype=np.longdouble) for X in (M, C, K))
        band = pf.eigenvalues(pipe, v, n_modes=4)
        dense = pf.eigenvalues(pipe, v)
        errs_b, errs_d = [], []
        for z in band:
            # start vector: null vector of P(z) by one inverse iteration in long double
            P = (z*z*M + z*C + K).astype(np.clongdouble)
            x = lu_solve(P + 1e-30, np.ones(len(keep), dtype=np.clongdouble))
            x = lu_solve(P, x); x /= np.max(np.abs(x))
            ref = refine(M, C, K, z, x)
            d = dense[np.argmin(abs(dense - complex(ref)))]
            errs_b.append(float(abs(np.clongdouble(z) - ref) / abs(ref)))
            errs_d.append(float(abs(np.clongdouble(d) - ref) / abs(ref)))
        print(f"{n} el v={v}: band err {max(errs_b):.1e}  dense err {max(errs_d):.1e}")
