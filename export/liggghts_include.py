"""`--format liggghts`: an include file for LIGGGHTS 3.8 with the parameter mapping of the project's
code-to-code check (bench/crosscheck.py: materials, roll_lever, kernel, seeds) and comments on what
has no LIGGGHTS equivalent. Atom types: 1 corn, then the wall materials in core.names.SURFACES order.
"""
from bench import crosscheck
from bench.crosscheck_runs import check_rolling
from core.names import SURFACES
from export.material import numerics, source_lines

MODEL = "model hertz tangential history rolling_friction cdt"   # the cross-check's pair and wall model


def render(mat):
    """The include file's text; ConfigError when [numerics] rolling_model is one LIGGGHTS lacks."""
    check_rolling({"numerics": numerics(mat)})
    doc, t = mat["doc"], mat["template_m"]
    p, spin = doc["params"], numerics(mat)["wall_spin"]
    types = ", ".join(f"{k + 2} {s}" for k, s in enumerate(SURFACES))
    primes = crosscheck.seeds(p["seed"])
    spin_note = ("as [numerics] wall_spin = \"own\" here" if spin == "own" else
                 f"while [numerics] wall_spin = \"{spin}\"\n#   here (YADE's law: against the spin relative to the "
                 "wall) has no equivalent")
    return f"""\
# The calibrated material, written by ./study export --format liggghts
{source_lines(mat)}
# Atom types: 1 corn, {types}: include after create_box {len(SURFACES) + 1}; walls use
#     fix w all wall/gran {MODEL} primitive type 2 zplane 0.0   (or mesh ...)
# Mapping (bench/crosscheck.py): Young's modulus 2 G (1 + nu); per type pair restitution, sliding friction
# and rolling friction; corn-corn rolling friction x {crosscheck.roll_lever(t):.4g} (cdt's lever r1 r2 / (r1 + r2)
# against YADE's (r1 + r2) / 2, averaged over the template's member-radius pairs), walls as they are (both
# use the member sphere's radius); wall-wall pairs never occur and repeat a wall's corn pair.
# No LIGGGHTS equivalent:
# - the per-pair rolling cap convention: YADE sets maxBendPl per contact (one eta per Ip2 functor, a
#   facet's reference radius 1e8 R); LIGGGHTS reads the per-type-pair matrix below directly.
# - rolling stiffness: YADE's moment is an elastic-plastic spring (krot {mat['krot_n_m_per_rad']:.4g} N m/rad,
#   [numerics] rolling_stiffness_factor) saturating at the cap; cdt is a constant torque.
# - rolling at a turning wall: cdt turns against the kernel's own spin, {spin_note}.
# - clump mass: YADE's clump integrates its mass on a grid ([numerics] clump_discretization; here
#   {mat['clump']['mass_kg']:.6g} kg), LIGGGHTS' multisphere template by Monte Carlo (ntry).
# Time step: [numerics] dt_rayleigh_fraction x the Rayleigh time of the smallest member sphere.
pair_style gran {MODEL}
pair_coeff * *
timestep {mat['dt_s']:.9g}
{crosscheck.materials(doc, t, walls=SURFACES)}
{crosscheck.kernel(t, p['density_kg_m3'], primes[0])}fix pdd all particledistribution/discrete {primes[1]} 1 kernel 1.0
# insert with: fix ins all insert/pack seed {primes[2]} distributiontemplate pdd ...
"""
