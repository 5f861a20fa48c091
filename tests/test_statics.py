"""The static start on fine meshes (tip w exact, agreement with the elastica, bounded Newton work).

Every run starts from the non-linear static shape at v = 0 under the transverse dead tip
force that gives the requested tip w (``pipeflow.simulation.initial_state``). Before the
fix it failed from 400 elements up (``tip_force = NaN`` at 400, 600, 1000; "did not
converge" at 500, 700, 800; every tip from 2000 up), though ``n_elements`` accepts 10 000.

References are independent of the finite-element code: the exact inextensible elastica of
a cantilever under a dead transverse tip load, θ'' = −α cos θ, θ(0) = 0, θ'(1) = 0 with
α = PL²/EI, both in closed form (``analytic.elastica_tip``, Bisshopp & Drucker 1945) and
as a shape from shooting (below).

Symbols and units: s arc length [m], (x, w) deformed position [m], θ slope [rad],
P tip force [N], EI [N·m²], EA [N], L [m]; the FE gives nodal (u, w, θ) with x = s + u.

Two pipes:

* the paper's (Lin & Tsai 1997 §4), whose axial strain P sin θ/EA ≤ α EI/(EA L²) =
  1.74e-5 α separates it from the inextensible elastica by more than the FE error of a
  fine mesh;
* the same section 100 times longer ("slender", strain ≤ 1.74e-9 α), where what is left
  is the discretisation error of the Hermite corotational element, O((L/n)²): measured
  when this file was written, max nodal error 0.043/n² (w/L = 0.5) and 0.001/n²
  (w/L = 0.073) in x/L, w/L and θ, and α off by −0.125/n² relative.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import integrate, optimize

sys.path.insert(0, str(Path(__file__).resolve().parent))

import analytic  # noqa: E402
import pipeflow as pf  # noqa: E402
from pipeflow.simulation import initial_state  # noqa: E402

PAPER = pf.Pipe.lin_tsai_1997()
SLENDER = pf.Pipe.lin_tsai_1997(length=100 * PAPER.length)


def static_start(pipe: pf.Pipe, n_elements: int, tip_w_over_l: float):
    """(α = PL²/EI, nodal (u, w, θ) of nodes 1 … n as (n, 3)) of the static start."""
    p = pipe.replace(n_elements=n_elements)
    force, d = initial_state(p, tip_w_over_l * p.length)
    return force * p.length**2 / p.bending_stiffness, np.asarray(d).reshape(-1, 3)


def elastica_shape(alpha: float, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(θ, x/L, w/L) of the exact inextensible elastica at arc lengths s/L, by shooting
    on the root curvature (DOP853, rtol 1e-13)."""

    def rhs(_, y):
        th, k, _x, _w = y
        return [k, -alpha * math.cos(th), math.cos(th), math.sin(th)]

    def run(k0, t_eval=None):
        return integrate.solve_ivp(rhs, (0.0, 1.0), [0.0, k0, 0.0, 0.0], method="DOP853",
                                   rtol=1e-13, atol=1e-15, t_eval=t_eval)

    k0 = optimize.brentq(lambda k0: run(k0).y[1, -1], 0.0, math.sqrt(2 * alpha) * (1 - 1e-12),
                         xtol=1e-15, rtol=1e-15)
    th, _k, x, w = run(k0, s).y
    return th, x, w


def alpha_for_tip(tip_w_over_l: float) -> float:
    """α of the exact elastica with tip deflection w/L (Bisshopp & Drucker, inverted)."""
    return optimize.brentq(lambda a: analytic.elastica_tip(a)[0] - tip_w_over_l, 1e-9, 1e4,
                           xtol=1e-15, rtol=1e-15)


def shape_error(alpha: float, d: np.ndarray) -> float:
    """max over the nodes of |x/L − x_e|, |w/L − w_e|, |θ − θ_e| against the elastica at α
    (``d`` in units of L, L, rad)."""
    n = d.shape[0]
    s = np.arange(1, n + 1) / n
    th, x, w = elastica_shape(alpha, s)
    return max(float(np.max(np.abs(s + d[:, 0] - x))),
               float(np.max(np.abs(d[:, 1] - w))),
               float(np.max(np.abs(d[:, 2] - th))))


def test_shooting_reproduces_the_closed_form_elastica():
    """The shape reference agrees with Bisshopp & Drucker's closed form at the tip."""
    for alpha in (0.22, 2.0, 10.0):
        th, x, w = elastica_shape(alpha, np.array([1.0]))
        delta, shortening = analytic.elastica_tip(alpha)
        assert abs(w[0] - delta) < 1e-11 and abs(1 - x[0] - shortening) < 1e-11


@pytest.mark.parametrize("n_elements", [400, 500, 600, 700, 800, 1000, 2000, 5000, 10_000])
@pytest.mark.parametrize("tip_w", [0.05, -0.2, 0.6])
def test_tip_w_is_the_requested_one_on_every_accepted_mesh(n_elements, tip_w):
    """The static start exists up to the largest accepted mesh, with tip w to 1e-9 L."""
    p = PAPER.replace(n_elements=n_elements)
    force, d = initial_state(p, tip_w)
    d = np.asarray(d)
    assert d.shape == (3 * n_elements,)
    assert np.all(np.isfinite(d)) and math.isfinite(force)
    assert abs(d[-2] - tip_w) <= 1e-9 * p.length
    assert np.sign(force) == np.sign(tip_w)


@pytest.mark.parametrize("n_elements", [400, 1000, 2000])
@pytest.mark.parametrize("tip_w_over_l", [0.0729, 0.5])
def test_shape_is_the_elastica_to_the_discretisation_error(n_elements, tip_w_over_l):
    """Slender pipe: the whole shape and the tip force match the exact elastica to the FE
    error, bounded by 0.1 (L/n)² (shape) and 0.3 (L/n)² (α, relative): the element's
    O(l²) with the constants measured at n = 100 … 2000 (0.043 and 0.125) doubled."""
    h2 = 1.0 / n_elements**2
    alpha, d = static_start(SLENDER, n_elements, tip_w_over_l)
    d = d / np.array([SLENDER.length, SLENDER.length, 1.0])
    assert abs(d[-1, 1] - tip_w_over_l) <= 1e-9
    assert abs(alpha / alpha_for_tip(tip_w_over_l) - 1) <= 0.3 * h2
    assert shape_error(alpha, d) <= 0.1 * h2


def test_shape_converges_at_second_order():
    """Halving the element length divides the slender pipe's shape error by 4."""
    errors = []
    for n in (500, 1000, 2000):
        alpha, d = static_start(SLENDER, n, 0.5)
        errors.append(shape_error(alpha, d / np.array([SLENDER.length, SLENDER.length, 1.0])))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(orders - 2.0) < 0.1), (errors, orders)


@pytest.mark.parametrize("n_elements", [400, 1000, 2000])
def test_paper_pipe_differs_from_the_elastica_by_its_axial_strain_only(n_elements):
    """Paper pipe: the FE shape is the extensible one, so it differs from the inextensible
    elastica by no more than the largest axial strain times L (plus the FE error)."""
    tip_w_over_l = 0.5
    alpha, d = static_start(PAPER, n_elements, tip_w_over_l)
    d = d / np.array([PAPER.length, PAPER.length, 1.0])
    strain = alpha * PAPER.bending_stiffness / (PAPER.axial_stiffness * PAPER.length**2)
    assert 1e-5 < strain < 1e-4
    assert abs(d[-1, 1] - tip_w_over_l) <= 1e-9
    assert shape_error(alpha, d) <= strain + 0.1 / n_elements**2
    assert abs(alpha / alpha_for_tip(tip_w_over_l) - 1) <= 2 * strain
