"""The axial oscillation behind a heavy tip (issue 26, point 1): where its energy comes from.

    python benches/axial_growth.py [--duration 4] [--quick]

Case: the paper's pipe (10 elements) with a tip mass of 10 % of (μp + μf)L at 19.5 m/s
(critical speed 18.08 m/s), the default scheme's formulation and corrector (consistent, Newton,
at most 4 passes) with generalized-α at the ρ∞ given, from the default 0.05 m static start.
The element matrices are rebuilt here in NumPy (checked against ``pf.global_matrices`` at a
deformed state first) to split the forces by term. Prints:

1. the straight pipe's modes near the axial one, the limit cycle's frequency f_c and the peaks
   of the tip element's chord strain above 60 Hz, in units of f_c (a harmonic of the cycle, or
   its own frequency?);
2. the growth against Δt (1 … 0.0625 ms) and ρ∞ (0.9, 1, 0): the largest chord strain per
   0.5 s window (windows starting at the times shown), the diagnostics' axial energy ratio, the
   growth rate σ of the tip element's strain above 120 Hz, and generalized-α's numerical damping
   rate ζω at 168 Hz for that Δt and ρ∞; the paper formulation for comparison;
3. the modes of M ẍ + C ẋ + K x = 0 frozen at 40 configurations over one cycle of the (stable)
   ρ∞ = 0 orbit, for the model's (M, C, K), with C = 0, and with the axial Coriolis block
   2μf v∫N_uᵀN_u,x added; and the smallest eigenvalue of the symmetric part of C (negative:
   the fluid damping feeds energy into some motion);
4. the mean power each term's force delivers to the motion above 120 Hz (the axial one), per
   0.5 s window, with the axial strain energy: the fluid's Coriolis (C_f Ḋ) and centrifugal
   (k_f d̄, with the consistent formulation's k_f d_rigid) forces, and two terms a conservative
   model would not have: the rotated mass (ṀḊ − ½∂(ḊᵀMḊ)/∂D, because the element mass is not
   isotropic: linear u, Hermite w) and the fictitious load's shear ((M1+M2)/l where the gradient
   of the strain energy has (M1+M2)/h); and the Coriolis quadratic form on that motion against
   the continuum's −μf v |ṙ(L)|²;
5. (not with ``--quick``) the frozen modes of the no-tip pipe at 24 m/s.

``--fixcheck TAG`` runs only the time-domain check of the fix the finding points to (the
tangential Coriolis block, ``model::element::axial_coriolis``, applied since): the tip-mass
case at 10 and 20 elements, 6 s, Δt = 1 and 0.25 ms, ρ∞ = 0.9 and 0.

The fix is applied: the consistent formulation's C now carries the axial Coriolis block, so
sections 2 and 4 (time runs of the core) show the fixed model, and section 3 rebuilds the
model before the fix by taking the block out of the core's C. The "before" numbers of the
theory page's section "The axial oscillation behind heavy tips" were measured with this script
on the build before the fix (commit 931901c, where the block was ``benches/axial_coriolis.patch``).
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
import pipeflow as pf
from pipeflow.analysis import limit_cycle

V = 19.5
GAUSS_X, GAUSS_W = np.polynomial.legendre.leggauss(6)


def make_pipe(n_elements: int = 10) -> pf.Pipe:
    base = pf.Pipe.lin_tsai_1997(n_elements=n_elements)
    mu = base.pipe_mass_per_length + base.fluid_mass_per_length
    return pf.Pipe.lin_tsai_1997(n_elements=n_elements, tip_mass=0.1 * mu * base.length)


# ---------------------------------------------------------------- element matrices (NumPy)
def shapes(l: float, xi: float):
    x2, x3 = xi * xi, xi ** 3
    n = np.array([0, 1 - 3 * x2 + 2 * x3, l * (x3 - 2 * x2 + xi), 0, 3 * x2 - 2 * x3, l * (x3 - x2)])
    nx = np.array([0, (-6 * xi + 6 * x2) / l, 3 * x2 - 4 * xi + 1, 0, (6 * xi - 6 * x2) / l, 3 * x2 - 2 * xi])
    nxx = np.array([0, (-6 + 12 * xi) / l ** 2, (6 * xi - 4) / l, 0, (6 - 12 * xi) / l ** 2, (6 * xi - 2) / l])
    u = np.array([1 - xi, 0, 0, xi, 0, 0])
    ux = np.array([-1 / l, 0, 0, 1 / l, 0, 0])
    return n, nx, nxx, u, ux


def integrate(l: float, f) -> np.ndarray:
    return sum(0.5 * w * l * f(*shapes(l, 0.5 * (x + 1))) for x, w in zip(GAUSS_X, GAUSS_W, strict=False))


class Elements:
    """Local matrices of the consistent formulation (no boundary terms) and the kinematics."""

    def __init__(self, pipe: pf.Pipe, v: float):
        self.n = pipe.n_elements
        self.l = l = pipe.length / pipe.n_elements
        mu = pipe.pipe_mass_per_length + pipe.fluid_mass_per_length
        muf = pipe.fluid_mass_per_length
        ea, ei = pipe.axial_stiffness, pipe.bending_stiffness
        self.m = mu * integrate(l, lambda n, nx, nxx, u, ux: np.outer(n, n) + np.outer(u, u))
        self.kp = integrate(l, lambda n, nx, nxx, u, ux: ei * np.outer(nxx, nxx) + ea * np.outer(ux, ux))
        self.cf = 2 * muf * v * integrate(l, lambda n, nx, nxx, u, ux: np.outer(n, nx))
        #: the axial Coriolis block 2 μf v ∫ N_uᵀ N_u,x (in the core's consistent C since the fix)
        self.ca = 2 * muf * v * integrate(l, lambda n, nx, nxx, u, ux: np.outer(u, ux))
        self.kf = muf * v * v * integrate(l, lambda n, nx, nxx, u, ux: np.outer(n, nxx))
        self.tip = pipe.tip_mass
        self.ea = ea

    def gather(self, x: np.ndarray) -> np.ndarray:
        """(..., n_nodes, 3) global, root row included → (..., n_el, 6)."""
        return np.concatenate([x[..., :-1, :], x[..., 1:, :]], axis=-1)

    def frames(self, d: np.ndarray):
        e = self.gather(d)
        dx, dy = self.l + e[..., 3] - e[..., 0], e[..., 4] - e[..., 1]
        h = np.hypot(dx, dy)
        c, s = dx / h, dy / h
        theta = np.arctan2(dy, dx)
        return e, h, c, s, theta

    @staticmethod
    def rot(c, s, x):
        """T x (global → local) for (..., 6) vectors."""
        y = np.empty_like(x)
        for b in (0, 3):
            y[..., b] = c * x[..., b] + s * x[..., b + 1]
            y[..., b + 1] = -s * x[..., b] + c * x[..., b + 1]
            y[..., b + 2] = x[..., b + 2]
        return y

    @staticmethod
    def spin(x):
        """J x with T' = J T: (u, w, θ) → (w, −u, 0) per node (local)."""
        y = np.zeros_like(x)
        for b in (0, 3):
            y[..., b], y[..., b + 1] = x[..., b + 1], -x[..., b]
        return y

    def dbar(self, e, c, s, theta):
        dl = self.rot(c, s, e)
        dr = np.zeros_like(dl)
        dr[..., 2], dr[..., 5] = theta, theta
        dr[..., 3], dr[..., 4] = self.l * (1 - c), self.l * s
        return dl - dr

    def powers(self, d, v, a=None):
        """Energy and the power terms at states d, v (..., n_nodes, 3)."""
        e, h, c, s, theta = self.frames(d)
        ev = self.gather(v)
        # θ̇ of each chord
        ddx, ddy = ev[..., 3] - ev[..., 0], ev[..., 4] - ev[..., 1]
        thdot = (c * ddy - s * ddx) / h
        db = self.dbar(e, c, s, theta)
        q = db @ self.kp.T                                   # local pipe force (A7 included)
        vl = self.rot(c, s, ev)                              # local velocities
        kin = 0.5 * np.einsum("...i,ij,...j->...", vl, self.m, vl).sum(-1)
        kin = kin + 0.5 * self.tip * (v[..., -1, 0] ** 2 + v[..., -1, 1] ** 2)
        strain = 0.5 * np.einsum("...i,...i->...", db, q).sum(-1)
        axial = (0.5 * self.ea / self.l * (h - self.l) ** 2).sum(-1)
        ffl = vl @ self.cf.T + db @ self.kf.T                # local fluid force
        p_fluid = -np.einsum("...i,...i->...", vl, ffl).sum(-1)
        p_mass = (thdot * np.einsum("...i,ij,...j->...", vl, self.m, self.spin(vl))).sum(-1)
        mm = q[..., 2] + q[..., 5]
        p_fict = (mm * (h - self.l) / self.l * thdot).sum(-1)
        return dict(energy=kin + strain, kinetic=kin, strain=strain, axial=axial,
                    p_fluid=p_fluid, p_mass=p_mass, p_fict=p_fict, strain_max=np.abs(h / self.l - 1).max(-1))

    def assemble(self, d, loc):
        """Σ_j T_jᵀ loc T_j at d over the free DOFs (one local matrix for every element)."""
        e, h, c, s, theta = self.frames(d)
        g = np.zeros((3 * self.n + 3, 3 * self.n + 3))
        for j in range(self.n):
            t = np.zeros((6, 6))
            for b in (0, 3):
                t[b:b + 2, b:b + 2] = [[c[j], s[j]], [-s[j], c[j]]]
                t[b + 2, b + 2] = 1
            g[3 * j:3 * j + 6, 3 * j:3 * j + 6] += t.T @ loc @ t
        return g[3:, 3:]

    def global_mck(self, d):
        """Assembled (M, C, K) at d over the free DOFs (the check against the core)."""
        e, h, c, s, theta = self.frames(d)
        n = 3 * self.n
        mats = [np.zeros((n + 3, n + 3)) for _ in range(3)]
        for j in range(self.n):
            t = np.zeros((6, 6))
            for b in (0, 3):
                t[b:b + 2, b:b + 2] = [[c[j], s[j]], [-s[j], c[j]]]
                t[b + 2, b + 2] = 1
            for g, loc in zip(mats, (self.m, self.cf + self.ca, self.kp + self.kf), strict=False):
                g[3 * j:3 * j + 6, 3 * j:3 * j + 6] += t.T @ loc @ t
        mats[0][-3, -3] += self.tip
        mats[0][-2, -2] += self.tip
        return [g[3:, 3:] for g in mats]


# ---------------------------------------------------------------- runs
def run(pipe, dt, rho, duration, v=V, record=("tip", "displacement", "velocity")):
    """The default scheme's formulation and corrector with generalized-α at ρ∞ = rho."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pf.NumericalWarning)
        return pf.simulate(pipe, v, duration, dt=dt, scheme="custom", formulation="consistent",
                           integrator="generalized_alpha", rho_inf=rho, iterations=4, corrector="newton",
                           record=record, progress=False)


def genalpha_damping(rho: float, omega_dt: float) -> float:
    """Numerical damping ratio of generalized-α (Chung & Hulbert 1993, α_m, α_f from ρ∞) for
    an undamped oscillator at ω Δt: from the eigenvalues of its one-step map."""
    am, af = (2 * rho - 1) / (rho + 1), rho / (rho + 1)
    gamma, beta = 0.5 - am + af, 0.25 * (1 - am + af) ** 2
    w2 = omega_dt ** 2
    # unknowns (d, vΔt, aΔt²)_{n+1}; the equation of motion at n+1−α_m (inertia), n+1−α_f (stiffness)
    lhs = np.array([[1, 0, -beta], [0, 1, -gamma], [(1 - af) * w2, 0, 1 - am]])
    rhs = np.array([[1, 1, 0.5 - beta], [0, 1, 1 - gamma], [-af * w2, 0, -am]])
    lam = np.linalg.eigvals(np.linalg.solve(lhs, rhs))
    lam = lam[np.argmax(np.abs(lam.imag))]
    r, phi = abs(lam), abs(np.angle(lam))
    return -np.log(r) / np.hypot(np.log(r), phi)


def highpass(x: np.ndarray, dt: float, f_cut: float) -> np.ndarray:
    """The part of x (time first) above f_cut (FFT, Hann-tapered ends discarded by the callers)."""
    spec = np.fft.rfft(x - x.mean(0), axis=0)
    spec[np.fft.rfftfreq(len(x), dt) < f_cut] = 0
    return np.fft.irfft(spec, len(x), axis=0)


def windows(x: np.ndarray, dt: float, width: float, how=np.max) -> np.ndarray:
    k = int(round(width / dt))
    m = len(x) // k
    return how(x[:m * k].reshape(m, k, *x.shape[1:]), axis=1)


def cycle_frequency(t, w, t0):
    sel = t >= t0
    y = w[sel] - w[sel].mean()
    tt = t[sel]
    i = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    tc = tt[i] - y[i] * (tt[1] - tt[0]) / (y[i + 1] - y[i])
    return (len(tc) - 1) / (tc[-1] - tc[0]), np.abs(y).max(), tc


def peaks(x, dt, fmin, count=4):
    n = len(x)
    sp = np.abs(np.fft.rfft((x - x.mean()) * np.hanning(n), 16 * n))
    fr = np.fft.rfftfreq(16 * n, dt)
    pk = [j for j in range(1, len(sp) - 1) if sp[j] > sp[j - 1] and sp[j] >= sp[j + 1] and fr[j] > fmin]
    pk = sorted(pk, key=lambda j: -sp[j])[:count]
    return [(fr[j], sp[j] / sp[pk[0]]) for j in pk]


def frozen_modes(el: Elements, pipe, v, d, extra_c=None, no_c=False):
    """Modes 100–250 Hz of M ẍ + C ẋ + K x = 0 frozen at the configuration d (the core's M, C, K
    rotated with the chords): (Re λ [1/s], f [Hz], share of the strain energy in chord stretch)."""
    M, C, K = pf.global_matrices(pipe, v, formulation="consistent", displacement=d)
    if extra_c is not None:
        C = C + el.assemble(d, extra_c)
    if no_c:
        C = 0 * C
    n = len(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    lam, vec = np.linalg.eig(A)
    _, _, c, s, _ = el.frames(d)
    out = []
    for j in np.nonzero((lam.imag > 2 * np.pi * 100) & (lam.imag < 2 * np.pi * 250))[0]:
        x = np.concatenate([[0, 0, 0], vec[:n, j]]).reshape(-1, 3)
        dh = c * (x[1:, 0] - x[:-1, 0]) + s * (x[1:, 1] - x[:-1, 1])
        share = (0.5 * el.ea / el.l * np.abs(dh) ** 2).sum() / (0.5 * np.real(np.conj(vec[:n, j]) @ K @ vec[:n, j]))
        out.append((lam[j].real, lam[j].imag / (2 * np.pi), share))
    return out


def most_axial(modes):
    return max(modes, key=lambda r: r[2])


def fixcheck(tag: str) -> None:
    """The tip-mass case at 10 and 20 elements, 6 s: amplitude and frequency of the last second
    (``limit_cycle``), max chord strain per second, the axial energy ratio and whether it warned.
    (Before the fix it was run on the build with and without the patch that added the block.)"""
    for n in (10, 20):
        pipe = make_pipe(n)
        el = Elements(pipe, V)
        for dt, rho in ((1e-3, 0.9), (2.5e-4, 0.9), (2.5e-4, 0.0)):
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                r = pf.simulate(pipe, V, 6.0, dt=dt, scheme="custom", formulation="consistent",
                                integrator="generalized_alpha", rho_inf=rho, iterations=4, corrector="newton",
                                record=("tip", "displacement"), progress=False)
            win = windows(np.abs(el.frames(r.displacement)[1] / el.l - 1).max(-1), dt, 1.0)
            lc = limit_cycle(r, window=1.0)
            print(f"{tag} {n:2d} elements, Δt = {dt * 1e3:4.2f} ms, ρ∞ = {rho}: tip {lc.amplitude * 1e3:.2f} mm, "
                  f"{lc.frequency:.3f} Hz; strain per second " + " ".join(f"{x:.1e}" for x in win)
                  + f"; ratio {r.diagnostics.axial_energy_ratio:.4f}; warned {bool(caught)}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=4.0)
    ap.add_argument("--quick", action="store_true", help="Δt ≥ 0.25 ms only, no no-tip case")
    ap.add_argument("--fixcheck", metavar="TAG", help="only the time-domain check of a build (see fixcheck)")
    args = ap.parse_args()
    if args.fixcheck:
        fixcheck(args.fixcheck)
        return
    t0 = time.process_time()
    pipe = make_pipe()
    T = args.duration
    el = Elements(pipe, V)
    muf = pipe.fluid_mass_per_length
    #: the axial Coriolis block 2 μf v ∫ N_uᵀ N_u,x of the continuum term 2 μf v ∂ṙ/∂s (local)
    c_axial = 2 * muf * V * integrate(el.l, lambda n, nx, nxx, u, ux: np.outer(u, ux))

    # -- 0. the NumPy matrices against the core's, at a deformed state
    d = np.asarray(pf.static_deflection(pipe, 0.05), dtype=float)
    d = d + 1e-3 * np.random.default_rng(0).standard_normal(d.shape) * [1, 1, 0.1]
    d[0] = 0
    err = max(np.abs(a - b).max() / np.abs(b).max()
              for a, b in zip(el.global_mck(d), pf.global_matrices(pipe, V, formulation="consistent", displacement=d), strict=False))
    print(f"pipe: 10 elements, tip mass {pipe.tip_mass * 1e3:.3f} g = 10 % of (μp + μf)L, v = {V} m/s")
    print(f"NumPy element matrices vs pf.global_matrices at a deformed state: max rel. difference {err:.1e}")

    # -- 1. frequencies
    ms = pf.modes(pipe, V)
    fr, ax, gr = (np.asarray(x) for x in (ms.frequency, ms.is_axial, ms.growth_rate))
    print("\n1. Frequencies")
    print("straight pipe at 19.5 m/s, modes 100–250 Hz: " + ", ".join(
        f"{f:.1f} Hz ({'axial' if a else 'bending'}, growth {g:+.2f}/s)" for f, a, g in zip(fr, ax, gr, strict=False) if 100 < f < 250))
    print(f"μf v = {muf * V:.3f} kg/s, μf v² / EA = {muf * V * V / pipe.axial_stiffness:.2e}")
    dt = 2.5e-4
    res = {rho: run(pipe, dt, rho, T) for rho in (0.9, 0.0)}
    for rho, r in res.items():
        strain = el.frames(r.displacement)[1][:, -1] / el.l - 1        # the tip element's chord strain
        for a, b in ((1.0, 2.5), (T - 1.5, T)):
            sel = (r.t >= a) & (r.t < b)
            fc, amp, _ = cycle_frequency(r.t[sel], r.tip[sel, 1], a)
            pk = peaks(strain[sel], dt, 60.0)
            print(f"ρ∞ = {rho}, Δt = 0.25 ms, {a:.1f}–{b:.1f} s: cycle {fc:.3f} Hz, tip {amp * 1e3:.1f} mm; "
                  "strain peaks above 60 Hz: " + ", ".join(f"{f:.1f} Hz = {f / fc:.2f} f_c ({h:.2f})" for f, h in pk))

    # -- 2. growth vs Δt and ρ∞
    print("\n2. Growth: max chord strain per 0.5 s window, the axial energy ratio (diagnostics), the growth rate σ"
          "\n   of the tip element's >120 Hz strain (fit over the windows between 1 s and 2e-3), and"
          "\n   generalized-α's numerical damping rate ζω at 168 Hz (the growing component)")
    cases = [(1e-3, 0.9), (5e-4, 0.9), (2.5e-4, 0.9), (1.25e-4, 0.9), (6.25e-5, 0.9),
             (1e-3, 1.0), (2.5e-4, 1.0), (1e-3, 0.0), (2.5e-4, 0.0)]
    if args.quick:
        cases = [(1e-3, 0.9), (2.5e-4, 0.9), (2.5e-4, 0.0)]
    w_ax = 2 * np.pi * 168.0
    print(" Δt [ms]   ρ∞  " + " ".join(f"{0.5 * i:>3.1f}s  " for i in range(int(T / 0.5))) + "  ratio   σ [1/s]  ζω [1/s]")
    for dt_, rho in cases:
        r = res[rho] if (dt_ == dt and rho in res) else run(pipe, dt_, rho, T, record=("tip", "displacement"))
        strain = el.frames(r.displacement)[1] / el.l - 1
        win = windows(np.abs(strain).max(-1), dt_, 0.5)
        hf = windows(np.abs(highpass(strain[:, -1], dt_, 120.0)), dt_, 0.25)
        tw = (np.arange(len(hf)) + 0.5) * 0.25
        top = np.argmax(hf > 2e-3) if (hf > 2e-3).any() else len(hf) - 1
        sel = (tw > 1.0) & (np.arange(len(hf)) <= top) & (np.arange(len(hf)) < len(hf) - 1)
        sigma = np.polyfit(tw[sel], np.log(hf[sel]), 1)[0] if sel.sum() >= 2 else float("nan")
        zw = genalpha_damping(rho, w_ax * dt_) * w_ax
        print(f"{dt_ * 1e3:8.4f}  {rho:3.1f}  " + " ".join(f"{x:.1e}" for x in win)
              + f"  {r.diagnostics.axial_energy_ratio:.3f}  {sigma:7.2f}  {zw:8.3f}")
    for dt_ in (1e-3, 2.5e-4):
        print(f"ζω at 168 Hz, Δt = {dt_ * 1e3:g} ms, by ρ∞: " + ", ".join(
            f"{rho}: {genalpha_damping(rho, w_ax * dt_) * w_ax:.2f}/s" for rho in (0.9, 0.8, 0.7, 0.6, 0.5, 0.3, 0.0)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pf.NumericalWarning)
        rp = pf.simulate(pipe, V, T, dt=dt, scheme="custom", formulation="paper", integrator="generalized_alpha",
                         rho_inf=0.9, iterations=4, corrector="newton", record=("tip", "displacement"), progress=False)
    win = windows(np.abs(el.frames(rp.displacement)[1] / el.l - 1).max(-1), dt, 0.5)
    print("paper formulation, Δt = 0.25 ms, ρ∞ = 0.9, Newton: " + " ".join(f"{x:.1e}" for x in win)
          + f"  ratio {rp.diagnostics.axial_energy_ratio:.3f}, tip {np.abs(rp.tip[rp.t > T - 1, 1]).max() * 1e3:.1f} mm")

    # -- 3. frozen modes along the periodic orbit (ρ∞ = 0)
    r = res[0.0]
    _, _, tc = cycle_frequency(r.t, r.tip[:, 1], T - 1.0)
    idx = np.searchsorted(r.t, np.linspace(tc[-3], tc[-2], 41)[:-1])
    print("\n3. Modes frozen at 40 configurations over one cycle of the ρ∞ = 0 orbit: the most stretch-dominated"
          "\n   mode in 100–250 Hz (Re λ > 0: it grows), min/mean/max over the cycle")
    for name, kw in (("before the fix (C − axial Coriolis)", dict(extra_c=-c_axial)),
                     ("C = 0 (fluid stiffness kept)", dict(no_c=True)),
                     ("the model's C (axial Coriolis included)", {})):
        rows = np.array([most_axial(frozen_modes(el, pipe, V, r.displacement[k], **kw)) for k in idx])
        print(f"   {name:38s} Re λ {rows[:, 0].min():+6.2f} / {rows[:, 0].mean():+6.2f} / {rows[:, 0].max():+6.2f} 1/s,"
              f"  f {rows[:, 1].min():.0f}–{rows[:, 1].max():.0f} Hz, stretch share {rows[:, 2].min():.2f}–{rows[:, 2].max():.2f}")
    straight = most_axial(frozen_modes(el, pipe, V, np.zeros_like(r.displacement[0])))
    print(f"   straight pipe with the axial Coriolis: the axial mode {straight[1]:.1f} Hz, Re λ {straight[0]:+.2f} 1/s"
          " (without it: 0, the axial modes are undamped)")
    for form in ("consistent", "paper"):
        lo = []
        for k in idx:
            _, C, _ = pf.global_matrices(pipe, V, formulation=form, displacement=r.displacement[k])
            lo.append(np.linalg.eigvalsh(0.5 * (C + C.T))[0])
        _, C0, _ = pf.global_matrices(pipe, V, formulation=form)
        if form == "consistent":
            full = [np.linalg.eigvalsh(0.5 * (C + C.T) - el.assemble(r.displacement[k], 0.5 * (c_axial + c_axial.T)))
                    for k in idx for _, C, _ in [pf.global_matrices(pipe, V, formulation=form,
                                                                    displacement=r.displacement[k])]]
            print(f"   consistent before the fix (no axial Coriolis): smallest eigenvalue of sym(C) over the cycle "
                  f"{min(x[0] for x in full):+.3f} kg/s")
        print(f"   {form} formulation: smallest eigenvalue of sym(C) [kg/s]: straight "
              f"{np.linalg.eigvalsh(0.5 * (C0 + C0.T))[0]:+.2e}, over the cycle {min(lo):+.3f} … {max(lo):+.3f}"
              f" (μf v = {muf * V:.3f})")

    # -- 4. power into the high-frequency motion
    print("\n4. Mean power [mW] into the >120 Hz motion (ẋ_hf · force of the term, forces from the whole state),"
          "\n   per 0.5 s window, and the max axial strain energy Σ ½EA ε² l [mJ]; Δt = 0.25 ms")
    for rho in (0.9, 0.0):
        r = res[rho]
        e, h, c, s, th = el.frames(r.displacement)
        ev = el.gather(r.velocity)
        vl = el.rot(c, s, ev)
        db = el.dbar(e, c, s, th)
        q = db @ el.kp.T
        def glob(y, c=c, s=s):  # Tᵀ y
            return el.rot(c, -s, y)

        ddx, ddy = ev[..., 3] - ev[..., 0], ev[..., 4] - ev[..., 1]
        thd = (c * ddy - s * ddx) / h
        mjv = el.spin(vl) @ el.m.T
        dth = np.stack([s, -c, 0 * s, -s, c, 0 * s], -1) / h[..., None]
        forces = {
            "Coriolis": -glob(vl @ (el.cf + el.ca).T),
            "centrifugal": -glob(db @ el.kf.T),
            # Ṁ Ḋ − ½ ∂(ḊᵀMḊ)/∂D: the inertia terms a Lagrangian model has and M D̈ omits
            "rotated mass": thd[..., None] * glob(mjv - el.spin(vl @ el.m.T))
                            - dth * np.einsum("...i,...i->...", vl, mjv)[..., None],
            # ∇ Σ½ d̄ᵀk_p d̄ − Σ Tᵀ k_p d̄: shear (M1+M2)/h against (M1+M2)/l
            "fictitious": ((q[..., 2] + q[..., 5]) * (1 / h - 1 / el.l))[..., None]
                          * np.stack([-s, c, 0 * s, s, -c, 0 * s], -1),
        }
        vh = highpass(ev.reshape(len(ev), -1), dt, 120.0).reshape(ev.shape)
        e_ax = windows(el.powers(r.displacement, r.velocity)["axial"], dt, 0.5)
        pw = {k: 1e3 * windows(np.einsum("tei,tei->t", vh, f), dt, 0.5, np.mean) for k, f in forces.items()}
        # the Coriolis quadratic form on the hf velocity against the continuum's −μf v |ṙ_hf(L)|²
        vhl = el.rot(c, s, vh)
        q_model = -np.einsum("tei,ij,tej->t", vhl, el.cf + el.ca, vhl)
        q_cont = -muf * V * (vh[:, -1, 3] ** 2 + vh[:, -1, 4] ** 2)
        qm, qc = 1e3 * windows(q_model, dt, 0.5, np.mean), 1e3 * windows(q_cont, dt, 0.5, np.mean)
        print(f"   ρ∞ = {rho}:  from [s]" + "".join(f"{k:>14s}" for k in pw) + "   E_axial   −ẋ_hfᵀCẋ_hf  −μf v|ṙ_hf(L)|²")
        for i in range(1, len(e_ax) - 1):          # the first and last windows: FFT edge effects
            print(f"          {0.5 * i:5.1f}  " + "".join(f"{pw[k][i]:14.3f}" for k in pw)
                  + f"  {1e3 * e_ax[i]:8.3f}  {qm[i]:11.3f}  {qc[i]:13.3f}")

    # -- 5. the no-tip case at 24 m/s (issue 26: it grows with ρ∞ = 1)
    if not args.quick:
        bare = pf.Pipe.lin_tsai_1997()
        elb = Elements(bare, 24.0)
        rb = run(bare, 1e-3, 0.0, 4.0, v=24.0, record=("tip", "displacement"))
        _, _, tcb = cycle_frequency(rb.t, rb.tip[:, 1], 3.0)
        idx = np.searchsorted(rb.t, np.linspace(tcb[-3], tcb[-2], 41)[:-1])
        cab = 2 * bare.fluid_mass_per_length * 24.0 * integrate(elb.l, lambda n, nx, nxx, u, ux: np.outer(u, ux))
        print("\n5. No tip mass, 24 m/s, frozen modes over one cycle of the ρ∞ = 0 orbit (Δt = 1 ms), the most"
              " stretch-dominated mode in 100–250 Hz:")
        for name, kw in (("before the fix (C − axial Coriolis)", dict(extra_c=-cab)), ("the model's M, C, K", {})):
            rows = np.array([most_axial(frozen_modes(elb, bare, 24.0, rb.displacement[k], **kw)) for k in idx])
            print(f"   {name:38s} Re λ {rows[:, 0].min():+6.2f} / {rows[:, 0].mean():+6.2f} / {rows[:, 0].max():+6.2f} 1/s,"
                  f"  f {rows[:, 1].min():.0f}–{rows[:, 1].max():.0f} Hz")
    print(f"\nCPU {time.process_time() - t0:.0f} s")


if __name__ == "__main__":
    main()
