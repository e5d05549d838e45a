"""`--format edem`: the calibrated material in EDEM's terms (Markdown tables): Hertz-Mindlin (no slip),
per material Poisson's ratio, shear modulus and density, per pair restitution, static and rolling
friction, the multi-sphere particle, and the rolling convention (physics.rolling_lever)."""
import textwrap

from core.names import PAIRS, SURFACES
from export.material import numerics, source_lines
from physics.rolling_lever import edem_factor


def rolling(mat):
    """(factor on our rolling friction for EDEM's standard model, the convention stated)."""
    if numerics(mat)["rolling_model"] == "edem_standard":
        return 1.0, ("The study ran with EDEM's lever ([numerics] rolling_model = \"edem_standard\": the cap "
                     "mu_r R Fn with R the distance from the kernel's centre of mass to the contact point), so the "
                     "values are EDEM's as they are (factor 1).")
    factor = edem_factor(mat["template_m"])
    return factor, (
        "Ours ([numerics] rolling_model = \"cdt\", yade_scripts/contact.py): the cap mu_r R Fn with R the radius of "
        "the touching member sphere (corn-corn: the mean of the two members' radii), since a clump's shape "
        "already resists rolling through its geometry. EDEM's standard rolling friction takes R = the distance "
        "from the particle's centre of mass to the contact point. For contact points spread uniformly over "
        f"the {mat['shape']}-sphere template's exposed surface the mean caps agree when mu_r(EDEM) = "
        f"{factor:.4f} x mu_r(ours) (mean member radius / mean centre-of-mass distance; 1 for a 1-sphere "
        "kernel); on other contact distributions the two differ. Both oppose the rotation relative to a static "
        "wall; EDEM opposes each particle's own rotation (between two kernels, and at a turning wall unless "
        "[numerics] wall_spin = \"own\"), ours the relative one through an elastic-plastic spring "
        f"(krot {mat['krot_n_m_per_rad']:.4g} N m/rad) saturating at the cap.")


def table(head, rows):
    """A Markdown table."""
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    return "\n".join(lines + ["| " + " | ".join(str(c) for c in r) + " |" for r in rows])


def render(mat):
    """The EDEM table's text."""
    p, mats = mat["doc"]["params"], mat["doc"]["setup"]["materials"]
    factor, convention = rolling(mat)
    density = {n: p["density_kg_m3"] if n == "corn" else m["density_kg_m3"] for n, m in mats.items()}
    materials = [(n, f"{m['poisson']:g}", f"{m['shear_modulus_pa']:.6g}", f"{density[n]:.6g}")
                 for n, m in mats.items()]
    others = dict(zip(PAIRS, ("corn", *SURFACES)))
    pairs = [(f"corn - {others[c]}", f"{p[f'{c}_rest']:.6g}", f"{p[f'{c}_stat']:.6g}", f"{p[f'{c}_roll']:.6g}",
              f"{p[f'{c}_roll'] * factor:.6g}") for c in PAIRS]
    spheres = [(k + 1, *(f"{v * 1e3:.4g}" for v in s)) for k, s in enumerate(mat["template_m"])]
    c, k = mat["clump"], mat["kernel"]
    return f"""\
# The calibrated material in EDEM's terms, written by ./study export --format edem

{source_lines(mat, comment="-")}

Physics: Hertz-Mindlin (no slip) for particle-particle and particle-geometry contacts, with
standard rolling friction (the convention below). Time step used: {mat['dt_s']:.4g} s
({p['dt_rayleigh_fraction']:g} x the Rayleigh time of the smallest sphere).

## Materials

{table(("material", "Poisson's ratio", "shear modulus [Pa]", "density [kg/m3]"), materials)}

## Interactions

{table(("pair", "coefficient of restitution", "coefficient of static friction",
        "coefficient of rolling friction (ours)", "coefficient of rolling friction (EDEM standard)"), pairs)}

## Particle: corn, {len(mat['template_m'])}-sphere template

{table(("sphere", "x [mm]", "y [mm]", "z [mm]", "radius [mm]"), spheres)}

Mass {c['mass_kg']:.6g} kg, volume {c['volume_m3']:.6g} m3, principal moments of inertia
{', '.join(f'{v:.4g}' for v in c['principal_inertia_kg_m2'])} kg m2 (the sphere union, overlaps counted
once: compare with the properties EDEM calculates for the template).
The lab's kernel (T1): mass {k['mass_g'][0]:g} g, particle density {k['particle_density_kg_m3'][0]:g} kg/m3,
loose fill bulk density {k['loose_fill_bulk_density_kg_m3']:g} kg/m3.

## Rolling convention

{textwrap.fill(convention, 100)}
"""
