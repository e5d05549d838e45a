"""Elastic contact numbers that need no YADE: modulus, Rayleigh time step,
rolling-spring stiffness (SI units)."""
import math


def young(shear_modulus, poisson):
    """Young's modulus [Pa] from shear modulus [Pa] and Poisson's ratio."""
    return 2.0 * shear_modulus * (1.0 + poisson)


def rayleigh_time(radius, density, shear_modulus, poisson):
    """Rayleigh time step [s] of a sphere of `radius` [m]."""
    return math.pi * radius * math.sqrt(density / shear_modulus) / (0.1631 * poisson + 0.8766)


def rolling_stiffness(factor, inertia_min, dt):
    """Rolling spring krot [N m/rad] = factor * I_min / dt^2; the rotational
    oscillation of the lightest clump then takes 2 pi / sqrt(factor) steps."""
    return factor * inertia_min / dt ** 2
