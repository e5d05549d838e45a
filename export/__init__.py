"""`./study export`: the calibrated material of a profile for other DEM codes (material.py reads it;
one module per format renders it, imported when used)."""
from importlib import import_module

FORMATS = {                       # --format: (module, its render function, default file name)
    "yade": ("yade_fragment", "render", "material_yade.py"),
    "liggghts": ("liggghts_include", "render", "material_liggghts.in"),
    "edem": ("edem", "render", "material_edem.md"),
    "csv": ("tables", "render_csv", "material.csv"),
    "json": ("tables", "render_json", "material.json"),
}


def render(fmt, mat):
    """The text of material `mat` (material.build) in format `fmt`."""
    module, func, _ = FORMATS[fmt]
    return getattr(import_module(f"export.{module}"), func)(mat)
