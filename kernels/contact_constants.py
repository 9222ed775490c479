"""Greenwood-Tripp constants and helpers without Taichi (kernels/contact.py explains them).

ringsim_ti.batch assembles the flank contact's force scale (kernels/ring_axial.py) and
``ringsim check`` validates cases without importing Taichi and the kernel modules.
"""
import math

GT_PRESSURE_CONST = 16.0 * math.sqrt(2.0) * math.pi / 15.0


def composite_modulus(e1, nu1, e2, nu2):
    """E' [Pa] with 1/E' = (1-nu1^2)/E1 + (1-nu2^2)/E2 (thesis eq. 47). NumPy or floats."""
    return 1.0 / ((1.0 - nu1 * nu1) / e1 + (1.0 - nu2 * nu2) / e2)


def contact_force_scale(area, sigma_s, summit_density, summit_radius, e_prime):
    """A K E' [N]: a contact of nominal area A [m^2] carries this times F_5/2(h / sigma_s),
    K = (16 sqrt 2 pi / 15) (eta beta sigma_s)^2 sqrt(sigma_s / beta). NumPy or floats."""
    nbs = summit_density * summit_radius * sigma_s
    return area * GT_PRESSURE_CONST * nbs * nbs * (sigma_s / summit_radius) ** 0.5 * e_prime
