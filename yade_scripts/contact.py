"""Hertz-Mindlin contact with per-pair sliding friction, rolling friction and
restitution (YADE 2023.02a).

Law: `Law2_ScGeom_MindlinPhys_Mindlin(includeMoment=True)`; normal force
kno * delta^1.5, Mindlin tangential spring, Coulomb cap mu_s Fn, viscous
damping whose ratio Ip2 derives from the pair's restitution (`en`, `es`).
Friction and restitution are MatchMakers keyed by material pair.

Rolling resistance: YADE's moment is an elastic-plastic spring (stiffness
krot) capped at maxBendPl * Fn, maxBendPl = eta * (refR1 + refR2) / 2 set once
per contact by the Ip2 functor. It acts as the constant-torque model
|M| = mu_r R Fn once rolling (the stiff spring saturates within ~1e-4 rad, see
`rolling_stiffness`). Which R: the radius of the member sphere that touches
(its local curvature), not the distance from the clump's centre of mass. A
clump's shape already resists rolling through its geometry; using the
centre-of-mass distance would count that twice. For two spheres of radii
R1, R2 the cap uses R = (R1 + R2) / 2, as YADE does.

One Ip2 has one `eta`, so per-pair rolling friction uses two functors that
YADE dispatches by material class:

* corn-corn: corn is a `PartialSatMat` (a FrictMat subclass with nothing
  else used here) so its pairs go to `Ip2_PartialSatMat_PartialSatMat_MindlinPhys`,
  the same Hertz-Mindlin Ip2 (identical kno, kso, damping, friction), with
  eta = mu_r(corn-corn).
* corn-wall: walls are plain FrictMat, so corn-wall pairs go to
  `Ip2_FrictMat_FrictMat_MindlinPhys`. With `Ig2_Facet_Sphere_ScGeom6D(hertzian=True)`
  (the correct sphere-plane Hertz radius) YADE gives the facet a reference
  radius of 1e8 R, so eta = mu_r * FACET_ETA_SCALE makes the cap mu_r R.
* A scene whose walls need different mu_r (e.g. a user's auger with screw and
  plate apart) gets the first surface's value natively; the others are set
  per contact after each step by `WallRolling` (a PyRunner: costly, used only then).
* mu_r = 0: YADE treats a cap of 0 as "no cap", so a zero rolling friction is
  imposed as a zero rolling stiffness (krot = 0) instead.

[numerics] rolling_model = "edem_standard" replaces that R by EDEM's lever, the
distance from the contact point to the kernel's centre of mass (`com_lever`),
set once per contact by `ComLever` (see there for what it leaves as it is).

[numerics] wall_spin = "own": at a turning wall (the auger's screw) the rolling moment opposes the
kernel's own spin, as EDEM's standard model and LIGGGHTS' cdt at walls do, instead of its spin
relative to the wall (YADE's law, "relative"); `OwnSpin`, a per-step hook on the turning walls only.
"""
import math

from yade import (FrictMat, Ig2_Facet_Sphere_ScGeom6D, Ig2_Sphere_Sphere_ScGeom6D, InteractionLoop,
                  Ip2_FrictMat_FrictMat_MindlinPhys, Ip2_PartialSatMat_PartialSatMat_MindlinPhys,
                  Law2_ScGeom_MindlinPhys_Mindlin, MatchMaker, O, PartialSatMat, Sphere, Vector3)

from core.names import SURFACE_PAIR, SURFACES
from physics.elastic import young

ZERO = Vector3(0, 0, 0)
FACET_REF_RADIUS = 1e8                   # Ig2_Facet_Sphere_ScGeom6D(hertzian=True): facet refR = 1e8 x sphere R
FACET_ETA_SCALE = 2.0 / (1.0 + FACET_REF_RADIUS)
LEVER_PERIOD = 10                        # [steps] between ComLever passes (edem_standard)


def materials(props, params):
    """{name: material} for corn (PartialSatMat, see module doc) and the wall
    materials (FrictMat), not yet in O.materials; props: {name: {density_kg_m3,
    shear_modulus_pa, poisson}} (params.json setup), corn's density from `params`.

    frictionAngle is irrelevant: every pair's friction comes from the MatchMaker.
    """
    out = {}
    for name, m in props.items():
        cls, rho = (PartialSatMat, params["density_kg_m3"]) if name == "corn" else (FrictMat, m["density_kg_m3"])
        out[name] = cls(young=young(m["shear_modulus_pa"], m["poisson"]), poisson=m["poisson"],
                        density=rho, frictionAngle=0.0, label=name)
    return out


def pair_values(params, mat_ids, field):
    """MatchMaker tuple ((id_corn, id_other, value), ...) for one property.

    field: 'stat' (returned as a friction angle [rad]), 'rest' (restitution).
    """
    corn = mat_ids["corn"]
    rows = [(corn, corn, params[f"cc_{field}"])]
    rows += [(corn, mat_ids[s], params[f"{SURFACE_PAIR[s]}_{field}"]) for s in SURFACES]
    if field == "stat":
        rows = [(a, b, math.atan(v)) for a, b, v in rows]
    return tuple(rows)


def interaction_loop(params, mat_ids, krot, wall_mu_r):
    """InteractionLoop with Hertz-Mindlin, per-pair friction/restitution and rolling.

    wall_mu_r: rolling friction of the corn-wall contacts handled natively.
    """
    rest = pair_values(params, mat_ids, "rest")
    common = dict(frictAngle=MatchMaker(matches=pair_values(params, mat_ids, "stat")),
                  en=MatchMaker(matches=rest), es=MatchMaker(matches=rest), ktwist=0.0)
    mu_cc = params["cc_roll"]
    corn_corn = Ip2_PartialSatMat_PartialSatMat_MindlinPhys(eta=mu_cc, krot=krot if mu_cc > 0 else 0.0,
                                                            label="ip2_corn_corn", **common)
    corn_wall = Ip2_FrictMat_FrictMat_MindlinPhys(eta=wall_mu_r * FACET_ETA_SCALE,
                                                  krot=krot if wall_mu_r > 0 else 0.0, label="ip2_corn_wall", **common)
    return InteractionLoop([Ig2_Sphere_Sphere_ScGeom6D(), Ig2_Facet_Sphere_ScGeom6D(hertzian=True)],
                           [corn_wall, corn_corn], [Law2_ScGeom_MindlinPhys_Mindlin(includeMoment=True)],
                           label="contacts")


def sphere_lever(i):
    """cdt's lever [m] of a corn-wall contact `i`: the touching sphere's radius."""
    return min(i.geom.refR1, i.geom.refR2)


def com_lever(i):
    """EDEM's lever [m] of contact `i`: the distance from the contact point to the centre of mass
    of the kernel in contact (a sphere's centre or its clump's), the mean of the two for corn-corn."""
    p, arms = i.geom.contactPoint, []
    for bid in (i.id1, i.id2):
        b = O.bodies[bid]
        if isinstance(b.shape, Sphere):
            arms.append((p - (O.bodies[b.clumpId].state.pos if b.isClumpMember else b.state.pos)).norm())
    return sum(arms) / len(arms)


class OwnSpin:
    """wall_spin = "own" on the turning walls `ids`. YADE's law adds -kr w_rel dt to a contact's
    bending moment each step, w_rel the bending part of (angVel2 - angVel1), the wall's spin included;
    apply() (a PyRunner every step after NewtonIntegrator) adds the wall's share back, -+ kr w_wall dt
    (minus when the wall is id1), so that the moment grows by -kr dt times the kernel's own spin (sign
    as the law's); the law's cap mu_r R Fn holds it at the next step."""

    def __init__(self, ids):
        self.ids = list(ids)

    def apply(self):
        """Correct the bending moment of every real contact of the turning walls."""
        dt = O.dt
        for wid in self.ids:
            w = O.bodies[wid].state.angVel
            for i in O.interactions.withBody(wid):
                if i.isReal and i.phys.kr > 0.0:
                    n = i.geom.normal
                    bend = (w - n * n.dot(w)) * (i.phys.kr * dt)
                    i.phys.momentBend = i.phys.momentBend - bend if i.id1 == wid else i.phys.momentBend + bend


class ComLever:
    """rolling_model = "edem_standard": the rolling cap of every contact made real since the last
    call set to maxBendPl = mu_r com_lever (EDEM's lever) instead of the Ip2 functor's member-sphere
    radius. apply() runs as a PyRunner every LEVER_PERIOD steps, so a contact keeps the cdt cap for
    at most that many steps, and its lever is the one at that moment (EDEM re-reads it every step).
    What stays cdt: the moment is YADE's elastic-plastic one on the relative rotation; EDEM's
    standard model turns each kernel against its own rotation (the same on a wall, not between two
    kernels that turn alike). The walls registered in `hooked` (a WallRolling) are left to it.

    mu_cc, mu_wall: corn-corn and native corn-wall rolling friction (-)."""

    def __init__(self, mu_cc, mu_wall, hooked):
        self.mu_cc, self.mu_wall, self.hooked, self.last = mu_cc, mu_wall, hooked.walls, -1

    def apply(self):
        """Set the cap of the contacts made real after the previous call."""
        last, self.last = self.last, O.iter
        for i in O.interactions:
            if not i.isReal or i.iterMadeReal <= last or i.id1 in self.hooked or i.id2 in self.hooked:
                continue
            corn_corn = isinstance(O.bodies[i.id1].shape, Sphere) and isinstance(O.bodies[i.id2].shape, Sphere)
            mu = self.mu_cc if corn_corn else self.mu_wall
            if mu > 0.0:
                i.phys.maxBendPl = mu * com_lever(i)


class WallRolling:
    """Rolling cap of the walls whose mu_r differs from the native one:
    maxBendPl = mu_r R (R = lever(contact): sphere_lever, or com_lever with edem_standard),
    kr = 0 if mu_r = 0.

    walls: {body id: mu_r}; apply() runs once per step (a PyRunner after
    NewtonIntegrator) so each new contact is fixed after its first step.
    """

    def __init__(self, krot, lever=sphere_lever):
        self.krot, self.walls, self.lever = krot, {}, lever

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
                        i.phys.maxBendPl = mu * self.lever(i)
                        i.phys.kr = self.krot
                    else:
                        i.phys.kr = 0.0
                        i.phys.momentBend = ZERO
