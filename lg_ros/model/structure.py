"""The linear structure of both gear models (MODEL.md §1-§2, §5): M, C, K, gravity, coupling.

Both models are written as  M u'' + C u' + K u = F_g - B g,  where g = [Fs, Ft] holds the
two nonlinear forces (strut, tire) and z = B^T u = [s, d] the stroke and tire deflection.
None of it depends on the design variables, so it is built and factored once per gear.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lg_ros.fixed_linalg import eigh, matmul
from lg_ros.model.params import GearParams

MODELS: tuple[str, str] = ('flexible', 'two_mass')

# One 4-node cubic Lagrange bar element (Eq. 10): consistent mass / (m) and stiffness / (EA/l).
ELEMENT_MASS = np.array([[128, 99, -36, 19], [99, 648, -81, -36],
                         [-36, -81, 648, 99], [19, -36, 99, 128]], dtype=float) / 1680.0
ELEMENT_STIFFNESS = np.array([[148, -189, 54, -13], [-189, 432, -297, 54],
                              [54, -297, 432, -189], [-13, 54, -189, 148]], dtype=float) / 40.0


# D[i, j] = dN_j/dxi at node i of the cubic Lagrange element on the nodes xi = 0, 1/3, 2/3,
# 1 (xi = z/l): exact in binary, so no solve is needed for it.
NODE_STRAIN = np.array([[-5.5, 9.0, -4.5, 1.0], [-1.0, -1.5, 3.0, -0.5],
                        [0.5, -3.0, 1.5, 1.0], [-1.0, 4.5, -9.0, 5.5]])


@dataclass(frozen=True)
class Structure:
    """Linear part of one model: n DOF, u[0] is the fuselage node."""
    model: str
    mass: np.ndarray          # (n, n)
    damping: np.ndarray       # (n, n)
    stiffness: np.ndarray     # (n, n)
    gravity: np.ndarray       # (n,)  F_g, including the lift
    coupling: np.ndarray      # (n, 2) B: strut force acts on B[:,0], tire force on B[:,1]
    stress1_u: np.ndarray     # (n,)  sigma_avg_1 = stress1_u.u + stress1_a.a + stress1_g.g + stress1_0
    stress1_a: np.ndarray     # (n,)
    stress1_g: np.ndarray     # (2,)
    stress1_0: float

    @property
    def n(self) -> int:
        return self.mass.shape[0]


def rod_first_mode(p: GearParams, length: float) -> float:
    """omega_i = (pi/2) sqrt(E/rho)/l_i, first fixed-free axial mode (rad/s)."""
    return 0.5 * math.pi * math.sqrt(p.E_rod / p.rho_rod) / length


def flexible_structure(p: GearParams) -> Structure:
    """The 8-DOF rigid-flexible model of MODEL.md §2."""
    m1, m2 = p.m1, p.m2
    k1, k2 = p.E_rod * p.A1 / p.l1, p.E_rod * p.A2 / p.l2
    beta1 = 2 * p.zeta_rod / rod_first_mode(p, p.l1)
    beta2 = 2 * p.zeta_rod / rod_first_mode(p, p.l2)
    mass = np.zeros((8, 8))
    stiffness = np.zeros((8, 8))
    damping = np.zeros((8, 8))
    for rod, (m, k, beta) in enumerate(((m1, k1, beta1), (m2, k2, beta2))):
        block = slice(4 * rod, 4 * rod + 4)
        mass[block, block] = m * ELEMENT_MASS
        stiffness[block, block] = k * ELEMENT_STIFFNESS
        damping[block, block] = beta * k * ELEMENT_STIFFNESS
    mass[0, 0] += p.M
    mass[7, 7] += p.m_wheel
    gravity = np.zeros(8)
    gravity[0] = (p.M + m1 / 2) * p.g - p.lift
    gravity[3] = m1 * p.g / 2
    gravity[4] = m2 * p.g / 2
    gravity[7] = (m2 / 2 + p.m_wheel) * p.g
    coupling = np.zeros((8, 2))
    coupling[3, 0], coupling[4, 0], coupling[7, 1] = 1.0, -1.0, 1.0
    stress1_u = np.zeros(8)
    stress1_u[0], stress1_u[3] = p.E_rod / p.l1, -p.E_rod / p.l1
    return Structure('flexible', mass, damping, stiffness, gravity, coupling,
                     stress1_u, np.zeros(8), np.zeros(2), 0.0)


def two_mass_structure(p: GearParams) -> Structure:
    """The conventional two-mass model (Eq. 1): y1 = upper mass + rod 1, y2 = rod 2 + wheel,
    or the gear file's measured upper_mass and lower_mass (MODEL.md §12).

    Its rods are rigid, so their mean stress is the rigid-bar limit of the flexible model's
    sigma_avg: rod 1 carries Fs at its bottom and M*(g - a1) - L at its top, and
    sigma_avg_1 = (Fs - m1*(g - a1)/2) / A1 (exactly what E(u0 - u3)/l1 tends to as E grows).
    """
    m1_total, m2_total = p.two_mass_masses
    mass = np.diag([m1_total, m2_total])
    gravity = np.array([m1_total * p.g - p.two_mass_lift, m2_total * p.g])
    coupling = np.array([[1.0, 0.0], [-1.0, 1.0]])
    stress1_a = np.array([p.m1 / (2 * p.A1), 0.0])
    return Structure('two_mass', mass, np.zeros((2, 2)), np.zeros((2, 2)), gravity, coupling,
                     np.zeros(2), stress1_a, np.array([1.0 / p.A1, 0.0]),
                     -p.m1 * p.g / (2 * p.A1))


@dataclass(frozen=True)
class ModalForm:
    """A structure in its M-orthonormal modes u = shapes @ q, where each mode obeys
    q_i'' + damping_i q_i' + stiffness_i q_i = gravity_i - coupling[i] . g."""
    shapes: np.ndarray        # (n, n) Phi, Phi^T M Phi = I
    to_modal: np.ndarray      # (n, n) Phi^T M: q = to_modal @ u
    damping: np.ndarray       # (n,) diag(Phi^T C Phi)
    stiffness: np.ndarray     # (n,) diag(Phi^T K Phi), the squared natural frequencies
    gravity: np.ndarray       # (n,) Phi^T F_g
    coupling: np.ndarray      # (n, 2) Phi^T B


def modal_form(st: Structure, rtol: float = 1e-9) -> ModalForm:
    """The modes that diagonalise M, C and K together (C must be classical, e.g. Rayleigh),
    in lg_ros.fixed_linalg's fixed order of operations: the same bits under any BLAS.

    The eigenvectors are those of K + C * (|K| / |C|) / pi: any combination shares the modes
    of a classically damped structure, and a generic one splits frequencies that K alone
    repeats (where the eigenvectors of K would mix modes of different damping).
    """
    k_norm, c_norm = np.abs(st.stiffness).max(), np.abs(st.damping).max()
    combined = st.stiffness + (st.damping * (k_norm / c_norm / np.pi) if c_norm > 0 else 0.0)
    _, shapes = eigh(combined, st.mass)
    damping = matmul(matmul(shapes.T, st.damping), shapes)
    stiffness = matmul(matmul(shapes.T, st.stiffness), shapes)
    for name, matrix, scale in (('damping', damping, c_norm), ('stiffness', stiffness, k_norm)):
        off = matrix - np.diag(np.diag(matrix))
        if np.abs(off).max() > rtol * max(scale, 1e-300) * st.n:
            raise ValueError(f'the {st.model} structure is not classically damped: its modes '
                             f'do not diagonalise the {name} matrix')
    return ModalForm(shapes, matmul(shapes.T, st.mass), np.diag(damping).copy(),
                     np.diag(stiffness).copy(), matmul(shapes.T, st.gravity),
                     matmul(shapes.T, st.coupling))


def build_structure(p: GearParams, model: str) -> Structure:
    if model == 'flexible':
        return flexible_structure(p)
    if model == 'two_mass':
        return two_mass_structure(p)
    raise ValueError(f'model must be one of {", ".join(MODELS)}, got {model!r}')


def initial_displacement(p: GearParams, model: str) -> np.ndarray:
    """u(0) of MODEL.md §4: rod-1 nodes (or y1) at s0 = -P0*A/k_stop, the rest at 0."""
    s0 = p.stroke_preload
    if model == 'flexible':
        return np.array([s0] * 4 + [0.0] * 4)
    return np.array([s0, 0.0])


def rod_stresses(p: GearParams, model: str, u: np.ndarray, a: np.ndarray,
                 strut_force: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nodal stresses (k, 8) and mean stresses of rods 1 and 2 (k,), compression positive.

    u, a are (k, n) samples. Flexible: sigma = -E du/dz from the cubic shape functions.
    Two-mass (rigid rods): the axial force of a rigid bar, linear from its top load to its
    bottom load, divided by the area.
    """
    u = np.atleast_2d(u)
    if model == 'flexible':
        nodal = np.empty((u.shape[0], 8))
        nodal[:, :4] = -p.E_rod / p.l1 * matmul(u[:, :4], NODE_STRAIN.T)
        nodal[:, 4:] = -p.E_rod / p.l2 * matmul(u[:, 4:], NODE_STRAIN.T)
        avg1 = p.E_rod * (u[:, 0] - u[:, 3]) / p.l1
        avg2 = p.E_rod * (u[:, 4] - u[:, 7]) / p.l2
        return nodal, avg1, avg2
    a = np.atleast_2d(a)
    frac = np.array([0.0, 1 / 3, 2 / 3, 1.0])
    inertia1 = p.m1 * (p.g - a[:, 0])          # weight minus inertia of rigid rod 1
    inertia2 = p.m2 * (p.g - a[:, 1])
    top1 = strut_force - inertia1               # M*(g - a1) - L, from the upper mass equation
    nodal = np.empty((u.shape[0], 8))
    nodal[:, :4] = (top1[:, None] + inertia1[:, None] * frac) / p.A1
    nodal[:, 4:] = (strut_force[:, None] + inertia2[:, None] * frac) / p.A2
    avg1 = (top1 + inertia1 / 2) / p.A1
    avg2 = (strut_force + inertia2 / 2) / p.A2
    return nodal, avg1, avg2
