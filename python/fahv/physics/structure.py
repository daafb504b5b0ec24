"""Euler-Bernoulli beam model of the fuselage (finite elements, Hermite cubics).

The fuselage is a single free-free beam along the body x axis (nose at x = 0, x aft),
per foot of span.  Mass per unit length m(x) [slug/ft per ft span] and bending stiffness
EI(x) [lbf ft^2 per ft span] are piecewise constant over the elements; point masses may be
added at nodes.  Modes are normalized to unit modal mass, so the generalized coordinates
eta_i have units ft*slug^0.5 (deflection w = sum phi_i(x) eta_i, phi in slug^-0.5).

Sign convention: w positive up (+z); each mode is signed so that phi_i(nose) > 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def _element_matrices(l: float, EI: float, m: float):
    k = EI / l ** 3 * np.array([
        [12.0, 6 * l, -12.0, 6 * l],
        [6 * l, 4 * l * l, -6 * l, 2 * l * l],
        [-12.0, -6 * l, 12.0, -6 * l],
        [6 * l, 2 * l * l, -6 * l, 4 * l * l]])
    M = m * l / 420.0 * np.array([
        [156.0, 22 * l, 54.0, -13 * l],
        [22 * l, 4 * l * l, 13 * l, -3 * l * l],
        [54.0, 13 * l, 156.0, -22 * l],
        [-13 * l, -3 * l * l, -22 * l, 4 * l * l]])
    return k, M


def _hermite(xi: np.ndarray, l: float):
    N = np.stack([1 - 3 * xi ** 2 + 2 * xi ** 3,
                  l * (xi - 2 * xi ** 2 + xi ** 3),
                  3 * xi ** 2 - 2 * xi ** 3,
                  l * (-xi ** 2 + xi ** 3)])
    dN = np.stack([(-6 * xi + 6 * xi ** 2) / l,
                   1 - 4 * xi + 3 * xi ** 2,
                   (6 * xi - 6 * xi ** 2) / l,
                   -2 * xi + 3 * xi ** 2])
    return N, dN


@dataclass
class BeamModes:
    """Result of a modal analysis."""
    omega: np.ndarray            # (n_modes,) rad/s
    dofs: np.ndarray             # (n_modes, 2*(n_nodes)) nodal [w, w'] vectors
    x_nodes: np.ndarray
    total_mass: float
    x_cg: float
    I_cg: float                  # pitch inertia about the c.g. (slug ft^2 per ft)
    rigid_omega: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def _locate(self, x):
        x = np.atleast_1d(np.asarray(x, dtype=float))
        xn = self.x_nodes
        e = np.clip(np.searchsorted(xn, x, side="right") - 1, 0, len(xn) - 2)
        l = xn[e + 1] - xn[e]
        xi = np.clip((x - xn[e]) / l, 0.0, 1.0)
        return e, l, xi

    def phi(self, x) -> np.ndarray:
        """Mode shapes at x: array (n_modes, len(x)), units slug^-0.5."""
        e, l, xi = self._locate(x)
        N, _ = _hermite(xi, l)
        idx = np.stack([2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3])   # (4, nx)
        return np.einsum("kx,mkx->mx", N, self.dofs[:, idx])

    def dphi(self, x) -> np.ndarray:
        """Mode slopes dphi/dx at x: array (n_modes, len(x)), units slug^-0.5/ft."""
        e, l, xi = self._locate(x)
        _, dN = _hermite(xi, l)
        idx = np.stack([2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3])
        return np.einsum("kx,mkx->mx", dN, self.dofs[:, idx])


def beam_modes(x_nodes, m_elem, EI_elem, point_masses=(), bc: str = "free",
               n_modes: int = 3) -> BeamModes:
    """Modal analysis of an Euler-Bernoulli beam.

    x_nodes: (n+1,) node positions; m_elem, EI_elem: (n,) element mass per length and
    stiffness; point_masses: iterable of (x, mass) placed at the nearest node;
    bc: "free" (free-free: the two rigid-body modes are dropped) or "clamped-left"
    (cantilever clamped at x_nodes[0]).
    """
    x = np.asarray(x_nodes, dtype=float)
    n = len(x) - 1
    m_elem = np.broadcast_to(np.asarray(m_elem, dtype=float), (n,))
    EI_elem = np.broadcast_to(np.asarray(EI_elem, dtype=float), (n,))
    ndof = 2 * (n + 1)
    K = np.zeros((ndof, ndof))
    M = np.zeros((ndof, ndof))
    for i in range(n):
        l = x[i + 1] - x[i]
        ke, me = _element_matrices(l, EI_elem[i], m_elem[i])
        s = slice(2 * i, 2 * i + 4)
        K[s, s] += ke
        M[s, s] += me
    mass = float(np.sum(m_elem * np.diff(x)))
    first = float(np.sum(m_elem * np.diff(x) * 0.5 * (x[1:] + x[:-1])))
    for xp, mp in point_masses:
        j = int(np.argmin(np.abs(x - xp)))
        M[2 * j, 2 * j] += mp
        mass += mp
        first += mp * x[j]
    x_cg = first / mass
    # pitch inertia about the c.g. from the consistent mass matrix: rigid rotation mode
    rot = np.zeros(ndof)
    rot[0::2] = x - x_cg
    rot[1::2] = 1.0
    I_cg = float(rot @ M @ rot)

    keep = np.arange(ndof)
    if bc == "clamped-left":
        keep = keep[2:]
    elif bc != "free":
        raise ValueError("bc must be 'free' or 'clamped-left'")
    Kr = K[np.ix_(keep, keep)]
    Mr = M[np.ix_(keep, keep)]
    Lc = np.linalg.cholesky(Mr)
    Li = np.linalg.inv(Lc)
    A = Li @ Kr @ Li.T
    A = 0.5 * (A + A.T)
    lam, Y = np.linalg.eigh(A)
    V = Li.T @ Y                      # M-orthonormal: V^T Mr V = I
    n_rigid = 2 if bc == "free" else 0
    rigid = np.sqrt(np.abs(lam[:n_rigid]))
    sel = slice(n_rigid, n_rigid + n_modes)
    omega = np.sqrt(lam[sel])
    full = np.zeros((n_modes, ndof))
    full[:, keep] = V[:, sel].T
    # sign: positive at the free end x_nodes[0] (free-free) or at the tip (cantilever)
    ref = 0 if bc == "free" else 2 * n
    for i in range(n_modes):
        if full[i, ref] < 0:
            full[i] *= -1.0
    return BeamModes(omega, full, x, mass, x_cg, I_cg, rigid)


# --------------------------------------------------------------------------- vehicle beam

@dataclass
class MassModel:
    """Piecewise mass distribution of the vehicle (per ft of span)."""
    length: float
    base: float                          # uniform structure + TPS, slug/ft per ft span
    blocks: list                          # [(x_start, x_end, mass)] distributed blocks, slug

    def element_mass(self, x_nodes) -> np.ndarray:
        x = np.asarray(x_nodes)
        a, b = x[:-1], x[1:]
        m = np.full(len(a), self.base, dtype=float)
        for x0, x1, mb in self.blocks:
            overlap = np.clip(np.minimum(b, x1) - np.maximum(a, x0), 0.0, None)
            m += mb / (x1 - x0) * overlap / (b - a)
        return m


def vehicle_modes(mass_model: MassModel, EI: float, n_elem: int = 100,
                  n_modes: int = 3) -> BeamModes:
    x = np.linspace(0.0, mass_model.length, n_elem + 1)
    return beam_modes(x, mass_model.element_mass(x), EI, bc="free", n_modes=n_modes)


def generalized_forces(modes: BeamModes, x_load, f_load, point_loads=()) -> np.ndarray:
    """N_i = sum_k f_k phi_i(x_k) + sum_s F_s phi_i(x_s).

    x_load, f_load: positions and *integrated* normal loads (lbf per ft span, +z up) of
    the load elements (e.g. panel segments: pressure times length);
    point_loads: iterable of (x, Fz)."""
    x_load = np.asarray(x_load, dtype=float)
    f_load = np.asarray(f_load, dtype=float)
    N = modes.phi(x_load) @ f_load if x_load.size else np.zeros(len(modes.omega))
    for xs, Fs in point_loads:
        N = N + modes.phi([xs])[:, 0] * Fs
    return N
