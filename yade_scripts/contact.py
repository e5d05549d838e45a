"""Hertz-Mindlin contact with per-pair sliding friction, rolling friction and
restitution (YADE 2023.02a).

Law: `Law2_ScGeom_MindlinPhys_Mindlin(includeMoment=True)`; normal force
kno * delta^1.5, Mindlin tangential spring, Coulomb cap mu_s Fn, viscous
damping whose ratio Ip2 derives from the pair's restitution (`en`, `es`).

Rolling resistance: YADE's moment is an elastic-plastic spring (stiffness
krot) capped at maxBendPl * Fn. It acts as the constant-torque model
|M| = mu_r R Fn once rolling (the spring saturates within ~1e-3 rad, see
`rolling_stiffness`). Which R: the radius of the member sphere that touches
(its local curvature), not the distance from the clump's centre of mass. A
clump's shape already resists rolling through its geometry; using the
centre-of-mass distance would count that twice. For two spheres of radii
R1, R2, YADE takes R = (R1 + R2) / 2.

* corn-corn: Ip2 `eta` = mu_r gives maxBendPl = mu_r (R1 + R2) / 2 natively.
* corn-wall: Ip2 has one `eta` for all pairs, and with
  `Ig2_Facet_Sphere_ScGeom6D(hertzian=True)` (needed for the correct
  sphere-plane Hertz radius) the facet's reference radius is 1e8 R, so the cap
  is effectively off. `WallRolling` sets maxBendPl = mu_r(pair) R on every
  wall contact after each step; a new contact therefore carries an uncapped
  moment for one step only (at most krot |w| dt, negligible).
* mu_r = 0: YADE treats a cap of 0 as "no cap", so a zero rolling friction is
  imposed as a zero rolling stiffness (kr = 0, moment reset) instead.
"""
import math

from yade import (FrictMat, Ig2_Facet_Sphere_ScGeom6D, Ig2_Sphere_Sphere_ScGeom6D, InteractionLoop,
                  Ip2_FrictMat_FrictMat_MindlinPhys, Law2_ScGeom_MindlinPhys_Mindlin, MatchMaker, O, Vector3)

SURFACES = {"acrylic": "ca", "smooth_steel": "cs", "steel_plate": "cp"}
ZERO = Vector3(0, 0, 0)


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


def materials(cfg, params):
    """{name: FrictMat} for corn and the three wall materials (not yet in O.materials).

    frictionAngle is irrelevant: every pair's friction comes from the MatchMaker.
    """
    out = {}
    for name, m in cfg["materials"].items():
        rho = params["density_kg_m3"] if name == "corn" else m["density_kg_m3"]
        out[name] = FrictMat(young=young(m["shear_modulus_pa"], m["poisson"]), poisson=m["poisson"],
                             density=rho, frictionAngle=0.0, label=name)
    return out


def pair_values(params, mat_ids, field):
    """MatchMaker tuple ((id_corn, id_other, value), ...) for one property.

    field: 'stat' (returned as a friction angle [rad]), 'rest' (restitution).
    """
    corn = mat_ids["corn"]
    rows = [(corn, corn, params[f"cc_{field}"])]
    rows += [(corn, mat_ids[s], params[f"{p}_{field}"]) for s, p in SURFACES.items()]
    if field == "stat":
        rows = [(a, b, math.atan(v)) for a, b, v in rows]
    return tuple(rows)


def interaction_loop(params, mat_ids, krot):
    """InteractionLoop with Hertz-Mindlin, per-pair friction/restitution and rolling."""
    rest = pair_values(params, mat_ids, "rest")
    ip2 = Ip2_FrictMat_FrictMat_MindlinPhys(
        frictAngle=MatchMaker(matches=pair_values(params, mat_ids, "stat")),
        en=MatchMaker(matches=rest), es=MatchMaker(matches=rest),
        eta=params["cc_roll"], krot=krot if params["cc_roll"] > 0 else 0.0, ktwist=0.0)
    return InteractionLoop([Ig2_Sphere_Sphere_ScGeom6D(), Ig2_Facet_Sphere_ScGeom6D(hertzian=True)], [ip2],
                           [Law2_ScGeom_MindlinPhys_Mindlin(includeMoment=True)], label="contacts")


class WallRolling:
    """Per-pair rolling cap on wall contacts: maxBendPl = mu_r R, kr = 0 if mu_r = 0.

    walls: {body id: mu_r}; call apply() once per step (a PyRunner after
    NewtonIntegrator) so each new wall contact is fixed after its first step.
    """

    def __init__(self, krot):
        self.krot, self.walls = krot, {}

    def add(self, ids, mu_r):
        """Register wall bodies `ids` with rolling friction `mu_r`."""
        self.walls.update({i: mu_r for i in ids})

    def remove(self, ids):
        """Forget wall bodies that were erased."""
        for i in ids:
            self.walls.pop(i, None)

    def apply(self):
        """Set the cap of every real contact of the registered walls."""
        for wid, mu in self.walls.items():
            for i in O.interactions.withBody(wid):
                if i.isReal:
                    if mu > 0.0:
                        i.phys.maxBendPl = mu * min(i.geom.refR1, i.geom.refR2)
                        i.phys.kr = self.krot
                    else:
                        i.phys.kr = 0.0
                        i.phys.momentBend = ZERO
