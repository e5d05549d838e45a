"""Names the whole study shares, defined once: design factors, tests and rigs,
material pairs and surfaces, and the files of a run folder."""

FACTORS = ("cc_stat", "cc_roll", "ca_stat", "ca_roll")     # the four friction factors of the design
TESTS = ("bucket", "anchor")                               # the two calibration tests
SCALED_RIGS = ("bucket", "anchor", "auger")                # rigs a profile may scale down
CHECK_RIGS = ("drop", "roll", "slide")                     # single-kernel physics checks
REPLAY_RIGS = ("pile",)                                    # rigs fed by a recorded auger stream (yade_scripts/pile.py)
RIGS = CHECK_RIGS + SCALED_RIGS + REPLAY_RIGS
PROFILE_RIGS = SCALED_RIGS + REPLAY_RIGS                   # rigs whose values a profile may override
FILL_RIGS = TESTS                                          # rigs that pour a fill (and can save or reload it)
PROFILES = ("smoke", "quick", "paper")
BED_SHAPE = 1                                              # the drop test's fixed bed: 1-sphere kernels

PAIRS = {"cc": "corn-corn", "ca": "corn-acrylic", "cs": "corn-smooth_steel", "cp": "corn-steel_plate"}
SUFFIX = {"stat": "static", "roll": "rolling", "rest": "restitution"}
SURFACES = ("acrylic", "smooth_steel", "steel_plate")       # wall materials
SURFACE_PAIR = {"acrylic": "ca", "smooth_steel": "cs", "steel_plate": "cp", "bed": "cc"}
ROLLING_MODELS = ("cdt", "edem_standard")                 # [numerics] rolling_model (yade_scripts/contact.py)
DEFAULT_ROLLING = "cdt"   # left out of a run's set-up (and hash) at this value: runs made before the key existed stay current
WALL_SPINS = ("relative", "own")                          # [numerics] wall_spin (yade_scripts/contact.py: OwnSpin)
DEFAULT_WALL_SPIN = "relative"                            # left out of a run's set-up (and hash) at this value, as above

# files of a run folder
PARAMS = "params.json"        # written by the parent before YADE starts: everything the child reads
RESULT = "result.json"        # written by the child when the run finished
MATERIAL = "material.json"    # a run kept in the repository: the material it belongs to (core.reference)
RESULT_NAN = "result.nan.json"
LOG = "log.txt"
MARKER = ".study-run"         # marks a folder as a run folder of this project (safe to overwrite)
PROFILE_CSV = "profile.csv"   # bucket height profile
SNAPSHOT = "particles.vtk"    # the bucket and anchor rigs' final particles (yade_scripts/bed.snapshot)
PARTICLES_NPZ = "particles.npz"   # a kept run's compact copy of particles.vtk (doe.committed)
FILL_NPZ = "fill.npz"         # a save_fill run's settled bed
STREAM_NPZ = "stream.npz"     # an auger run's recorded outlet stream (keep_pile = "stream")
CHECKPOINT_NPZ = "checkpoint.npz"   # a pile run's latest checkpoint (it resumes from it)
HEARTBEAT = "heartbeat"     # touched by the child every few seconds of wall time (runs.watch: the stall rule)
RUN_FILES = (RESULT, RESULT_NAN, PARAMS, HEARTBEAT)   # removed before a (re-)run so no stale result survives
