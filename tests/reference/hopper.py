"""An independent model of the vertical hopper of examples/hopper.toml (no hopleg, no
Pinocchio): the body (mass M) and the foot (m_f) on a vertical line, the leg force F
between them, integrated with scipy phase by phase.

- flight: M z_b'' = F - M g, m_f z_f'' = -F - m_f g, l = z_b - z_f (F > 0 pushes the two
  apart),
  F = k_f (L0 - l) - c_f l';
- touchdown (z_f falls through 0): the foot stops (a plastic impact of the foot alone: the
  leg transmits no impulse), the body keeps its velocity;
- stance (z_f = 0, l = z_b): M z_b'' = F - M g with F = k (L - l) - c l', L = L0 while the
  leg shortens and L0 + thrust from the bottom (l' = 0) on;
- lift-off when the ground's force on the foot, N = F + m_f g, falls through 0.

The return map runs from just before a touchdown, (l, z_b', z_f') with z_f = 0, to just
before the next; its fixed point by Newton, its multipliers from central differences.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

M, MF, G = 10.0, 1.0, 9.81
K, C, L0, THRUST = 5000.0, 20.0, 1.0, 0.05
KF, CF = 5000.0, 100.0
TOL = dict(rtol=1e-12, atol=1e-12, method="DOP853")


def _event(fn, direction):
    fn.terminal, fn.direction = True, direction
    return fn


def _stance(zb, vb, rest):
    return K * (rest - zb) - C * vb


def hop(s):
    """One return: (l, z_b', z_f') just before a touchdown -> the same just before the next,
    with the time it took and the phase times (stance, flight)."""
    l, vb, vf = s
    # touchdown: the foot stops
    t0 = 0.0
    # compression to the bottom (z_b' = 0)
    f1 = lambda t, y: [y[1], _stance(y[0], y[1], L0) / M - G]  # noqa: E731
    bottom = _event(lambda t, y: y[1], +1)
    r1 = solve_ivp(f1, (0, 5), [l, vb], events=bottom, **TOL)
    t1, y1 = r1.t_events[0][0], r1.y_events[0][0]
    # the push to lift-off: N = F + m_f g falls through 0
    rest = L0 + THRUST
    f2 = lambda t, y: [y[1], _stance(y[0], y[1], rest) / M - G]  # noqa: E731
    lift = _event(lambda t, y: _stance(y[0], y[1], rest) + MF * G, -1)
    r2 = solve_ivp(f2, (t1, t1 + 5), y1, events=lift, **TOL)
    t2, y2 = r2.t_events[0][0], r2.y_events[0][0]
    # flight until the foot falls through 0
    def f3(t, y):
        zb, zf, vb_, vf_ = y
        F = KF * (L0 - (zb - zf)) - CF * (vb_ - vf_)
        return [vb_, vf_, F / M - G, -F / MF - G]
    down = _event(lambda t, y: y[1], -1)
    r3 = solve_ivp(f3, (t2, t2 + 5), [y2[0], 0.0, y2[1], 0.0], events=down, **TOL)
    t3, y3 = r3.t_events[0][0], r3.y_events[0][0]
    return np.array([y3[0] - y3[1], y3[2], y3[3]]), t3 - t0, (t2 - t0, t3 - t2)


def fixed_point(s0, tol=1e-11, max_iter=30):
    s = np.asarray(s0, dtype=float)
    for _ in range(max_iter):
        r = hop(s)[0] - s
        if np.max(np.abs(r)) < tol:
            return s
        J = jacobian(s) - np.eye(3)
        s = s - np.linalg.solve(J, r)
    raise RuntimeError(f"no fixed point (residual {np.max(np.abs(r)):.2e})")


def jacobian(s, h=1e-6):
    s = np.asarray(s, dtype=float)
    cols = []
    for i in range(3):
        e = np.zeros(3)
        e[i] = h * max(1.0, abs(s[i]))
        cols.append((hop(s + e)[0] - hop(s - e)[0]) / (2 * e[i]))
    return np.array(cols).T
