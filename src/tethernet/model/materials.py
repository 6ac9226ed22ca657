"""Materials and contact-pair properties as data (docs/model.md §9, paper Tables 5 and 6).

A material is a density and elastic constants; a contact pair is the set of properties of the
contact between two materials. Both are plain data: a scenario may add materials and pairs in
its ``[materials]`` and ``[[contact_pairs]]`` tables without touching the physics.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Material:
    """An isotropic material.

    Attributes
    ----------
    name : str
    density : float
        rho, kg/m^3.
    young_modulus : float
        E, Pa.
    shear_modulus : float
        G, Pa.
    poisson_ratio : float
        nu, dimensionless.
    """

    name: str
    density: float
    young_modulus: float
    shear_modulus: float
    poisson_ratio: float


@dataclass(frozen=True)
class ContactPair:
    """Contact properties of a pair of materials (paper Table 6).

    Attributes
    ----------
    materials : tuple of str
        The two material names (order does not matter).
    alpha_c : float
        Hysteresis coefficient, s/m: restitution ``e = 1 - alpha_c v0``.
    mu_s, mu_k : float
        Static and kinetic friction coefficients (paper: ``mu_k = mu_s / 1.25``).
    bristle_stiffness : float
        k_b, N/m.
    bristle_damping : float
        c_b, N s/m.
    """

    materials: tuple[str, str]
    alpha_c: float
    mu_s: float
    mu_k: float
    bristle_stiffness: float
    bristle_damping: float


# Table 5. The paper prints rho = 1440 for aluminium too (real aluminium: 2700); docs/model.md §9
# keeps the printed value so that the corner-mass radius check value holds.
BUILTIN_MATERIALS: dict[str, Material] = {
    "kevlar": Material("kevlar", 1440.0, 70e9, 2.9e9, 0.36),
    "aluminium": Material("aluminium", 1440.0, 69e9, 25e9, 0.33),
}

# Table 6, with mu_k = mu_s / 1.25.
BUILTIN_PAIRS: tuple[ContactPair, ...] = (
    ContactPair(("aluminium", "aluminium"), 0.25, 0.42, 0.42 / 1.25, 1.05e8, 206.0),
    ContactPair(("aluminium", "kevlar"), 0.05, 0.19, 0.19 / 1.25, 1.05e8, 206.0),
    ContactPair(("kevlar", "kevlar"), 0.05, 0.2, 0.2 / 1.25, 1.05e8, 206.0),
)


def effective_young_modulus(a: Material, b: Material) -> float:
    """E* of Eq. 13: ``1/E* = (1 - nu_1^2)/E_1 + (1 - nu_2^2)/E_2`` (Pa)."""
    return 1.0 / ((1.0 - a.poisson_ratio**2) / a.young_modulus
                  + (1.0 - b.poisson_ratio**2) / b.young_modulus)


def effective_shear_modulus(a: Material, b: Material) -> float:
    """G* of Johnson's model: ``1/G* = (2 - nu_1)/G_1 + (2 - nu_2)/G_2`` (Pa)."""
    return 1.0 / ((2.0 - a.poisson_ratio) / a.shear_modulus
                  + (2.0 - b.poisson_ratio) / b.shear_modulus)


def pair_key(a: str, b: str) -> tuple[str, str]:
    """Order-free key of a material pair."""
    return (a, b) if a <= b else (b, a)
