"""`--format yade`: a script fragment for `yade -n -x` that sets up the calibrated material with the
project's own code (yade_scripts/scene.py Run, yade_scripts/contact.py), imported from this checkout.

What it builds, as every rig of the study does: corn a PartialSatMat and each wall material a FrictMat
(young = 2 G (1 + nu)); Hertz-Mindlin with per-pair friction and restitution MatchMakers; corn-corn
rolling friction on its own Ip2 functor; corn-wall rolling native for the first wall surface added and
set per contact (maxBendPl, WallRolling) for the others, since one Ip2 has one eta and a facet's
reference radius would otherwise make the cap meaningless (DESIGN.md, YADE facts); the fixed time
step and rolling stiffness from the template; clumps whose members carry the clump mass.
"""
from pprint import pformat

from core.config import ROOT
from export.material import source_lines

USE = '''\
# Use: exec this file in a YADE script (yade -n -x scene.py), then
#     ids = materials()                                # {material name: O.materials id}, O.dt set
#     add_wall(points, triangles, "acrylic")           # facets of a wall material: acrylic, smooth_steel, steel_plate
#     add_clump((x, y, z))                             # one kernel of the template, centre [m]
#     start()                                          # the engine chain with the contact law, gravity -z
#     RUN.advance(steps)
'''


def render(mat):
    """The fragment's text."""
    doc = pformat(mat["doc"], width=110)
    return f"""\
# The calibrated material, written by ./study export --format yade
{source_lines(mat)}
{USE}import sys

sys.path.insert(0, {str(ROOT)!r})   # the project checkout (yade_scripts/, core/, physics/)
from yade_scripts import scene  # noqa: E402

MATERIAL = {doc}
RUN = scene.Run(out=".", doc=MATERIAL)


def materials():
    \"\"\"Materials into O.materials (corn PartialSatMat, walls FrictMat), O.dt and the rolling stiffness.\"\"\"
    RUN.setup_contacts()
    return dict(RUN.mat)


def add_wall(points, triangles, surface):
    \"\"\"Fixed facets [m] of wall material `surface`; returns their body ids.\"\"\"
    return RUN.add_mesh(points, triangles, surface)


def add_clump(pos, ori=None):
    \"\"\"One kernel ({mat['shape']}-sphere template) at centre `pos` [m], orientation `ori` (Quaternion); its id.\"\"\"
    return RUN.add_clump(pos, ori)


def start(before_newton=(), after_newton=(), turning=()):
    \"\"\"O.engines: collider, contact law (per-pair friction, restitution, rolling), Newton, rolling hooks;
    `turning`: ids of walls an engine turns ([numerics] wall_spin).\"\"\"
    RUN.start(before_newton, after_newton, turning)
"""
