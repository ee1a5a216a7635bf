"""``honed examples DIR``: a small, deterministic input set for every command of the README tour.

Every file is made from a model with known parameters (stated in ``DIR/README.txt`` and in
:data:`EXAMPLES`), so that a command's answer can be checked against the truth:

- ``probe/``: the paper's simulated experiment (Smith & Zheng Sec. 9, PLT_B noise of Table 1,
  seed 0) -- touch points, the localized artifact, PLT readings before and after the move, the
  touch-probe reference planes, the truth (``truth.json``) and acceptance limits
  (``LIMITS.toml``);
- ``doe/``: the 20 runs of Subhas et al. Table 3 (``runs.csv``) and the tolerance-group II
  optimization spec with the paper's equations (``spec.toml``);
- ``edge/profiles/``: three synthetic hone profiles (CSV in µm; X3P profile) and an areal X3P
  scan of an edge, all with known radii;
- ``edge/radii.csv``: a nested insert/edge/position/scan study drawn from known variance
  components; ``edge/forces.csv``: cutting-force lines F = F0 + k·h with known coefficients.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from honed.workflows._base import Outcome

__all__ = ["EXAMPLES", "EXAMPLE_LIMITS", "ExampleSet", "examples", "write_areal_scan"]

#: Acceptance limits of a PLT probe calibration (``probe/LIMITS.toml``, :mod:`honed.io.limits`):
#: what a lab might accept of the PLT_B probe of the paper (its noise gives ~1.8 µm rms).
EXAMPLE_LIMITS = """\
# Acceptance limits of a PLT probe calibration (honed.io.limits)
max_residual_rms_um = 5.0
max_expanded_t_um = 50.0
max_condition_number = 200.0
"""

#: The known parameters behind the example files (what a command should find, within noise).
EXAMPLES: dict[str, Any] = {
    "probe": {"probe": "plt-b", "seed": 0, "tip_radius_mm": 0.5, "tip_offset_mm": "0,0,-120"},
    "profiles": {
        "sharp_hone.csv": {"radius_um": 25.0, "wedge_angle_deg": 70.0, "noise_um": 0.05},
        "asymmetric.csv": {
            "radius_um": 40.0,
            "wedge_angle_deg": 79.0,
            "k_factor": 1.6,
            "noise_um": 0.05,
        },
        "circular.x3p": {"radius_um": 50.8, "wedge_angle_deg": 79.0, "noise_um": 0.05},
    },
    "areal": {
        "file": "areal_edge.x3p",
        "radius_um": 35.0,
        "wedge_angle_deg": 79.0,
        "noise_um": 0.05,
        "rows": 41,
        "row_spacing_um": 4.0,
        "step_um": 1.0,
        "length_um": 160.0,
    },
    "radii": {
        "mean_um": 35.0,
        "inserts": 6,
        "edges": 2,
        "positions": 1,
        "scans": 3,
        "sd_insert_um": 2.0,
        "sd_edge_um": 1.0,
        "sd_position_um": 0.0,
        "sd_scan_um": 0.3,
        "seed": 11,
    },
    "forces": {
        "material": "IN718",
        "radii_um": (25.0, 50.0, 100.0),
        "h_mm": (0.02, 0.04, 0.06, 0.08, 0.1),
        "fc0_n_per_mm": {"25": 18.0, "50": 26.0, "100": 41.0},
        "kc_n_per_mm2": 2600.0,
        "ft0_n_per_mm": {"25": 22.0, "50": 34.0, "100": 57.0},
        "kt_n_per_mm2": 900.0,
        "sd_n_per_mm": 1.5,
        "seed": 12,
    },
}

#: Record 2 of the example X3P files: a fixed date keeps the files the same on every run.
_X3P_METADATA = {
    "date": "2000-06-01T12:00:00+00:00",
    "creator": "honed examples",
    "comment": "synthetic edge with a known hone radius (honed examples)",
}


@dataclass(frozen=True, slots=True, kw_only=True)
class ExampleSet(Outcome):
    """The example files written by ``honed examples DIR``."""

    folder: str
    files: list[str]

    report_title: ClassVar[str] = "honed examples"

    def summary(self) -> str:
        lines = [f"{len(self.files)} example files written to {self.folder}:"]
        lines += [f"  {name}" for name in self.files]
        lines.append(f"how each file was made: {Path(self.folder) / 'README.txt'}")
        lines.append("the README's command tour runs on these files")
        return "\n".join(lines)


def _write_profiles(folder: Path) -> list[Path]:
    """Three hone profiles (CSV, X3P) and one areal X3P scan with known radii."""

    from honed.edge.profile import Profile
    from honed.edge.synthetic import synthesize_edge_profile
    from honed.io.profiles import write_profile_csv
    from honed.io.x3p import write_x3p

    folder.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for i, (name, options) in enumerate(EXAMPLES["profiles"].items()):
        made, _truth = synthesize_edge_profile(rng=100 + i, **options)
        if name.endswith(".x3p"):
            profile = Profile(x=made.x, z=made.z, source=name, metadata=_X3P_METADATA)
            written.append(write_x3p(folder / name, profile))
        else:
            written.append(write_profile_csv(folder / name, Profile(x=made.x, z=made.z)))
    written.append(write_areal_scan(folder / EXAMPLES["areal"]["file"]))
    return written


def write_areal_scan(path: str | os.PathLike[str]) -> Path:
    """An areal X3P scan of a straight hone (:data:`EXAMPLES` ``"areal"``: known radius).

    The rows are profiles of the same edge with independent height noise, one every
    ``row_spacing_um`` along the edge; Record 2 has a fixed date, so the bytes are the same on
    every run.
    """
    import dataclasses

    import numpy as np

    from honed.edge.profile import make_surface
    from honed.edge.synthetic import synthesize_edge_profile
    from honed.io.x3p import write_x3p

    areal = EXAMPLES["areal"]
    rows = []
    x_ref = None
    for row in range(areal["rows"]):
        made, _truth = synthesize_edge_profile(
            radius_um=areal["radius_um"],
            wedge_angle_deg=areal["wedge_angle_deg"],
            noise_um=areal["noise_um"],
            step_um=areal["step_um"],
            length_um=areal["length_um"],
            rng=200 + row,
        )
        if x_ref is None:
            x_ref = made.x
        rows.append(np.interp(x_ref, made.x, made.z))
    assert x_ref is not None
    surface = make_surface(
        np.vstack(rows),
        dx=float(x_ref[1] - x_ref[0]),
        dy=float(areal["row_spacing_um"]),
        x0=float(x_ref[0]),
        source=Path(path).name,
    )
    return write_x3p(Path(path), dataclasses.replace(surface, metadata=_X3P_METADATA))


def _write_radii(path: Path) -> Path:
    """A nested insert > edge > position > scan study with known standard deviations [µm]."""
    import numpy as np

    from honed.io.edge import write_radii

    p = EXAMPLES["radii"]
    rng = np.random.default_rng(p["seed"])
    columns: dict[str, list[Any]] = {"insert": [], "edge": [], "position": [], "radius_um": []}
    columns["scan"] = []
    for i in range(p["inserts"]):
        r_insert = p["mean_um"] + rng.normal(0.0, p["sd_insert_um"])
        for e in range(p["edges"]):
            r_edge = r_insert + rng.normal(0.0, p["sd_edge_um"])
            for k in range(p["positions"]):
                r_site = r_edge + rng.normal(0.0, p["sd_position_um"])
                for s in range(p["scans"]):
                    columns["insert"].append(f"I{i + 1}")
                    columns["edge"].append(f"E{e + 1}")
                    columns["position"].append(float(k))
                    columns["scan"].append(s + 1)
                    r = r_site + rng.normal(0.0, p["sd_scan_um"])
                    columns["radius_um"].append(round(float(r), 3))
    return write_radii(path, columns)


def _write_forces(path: Path) -> Path:
    """Force lines F = F0(r) + k·h per edge radius, with N(0, sd²) scatter [N/mm]."""
    import numpy as np

    from honed.io.edge import write_forces

    p = EXAMPLES["forces"]
    rng = np.random.default_rng(p["seed"])
    table: dict[str, list[Any]] = {
        "material": [],
        "edge_radius_um": [],
        "h_mm": [],
        "fc_n_per_mm": [],
        "ft_n_per_mm": [],
    }
    for radius in p["radii_um"]:
        key = f"{radius:g}"
        for h in p["h_mm"]:
            table["material"].append(p["material"])
            table["edge_radius_um"].append(radius)
            table["h_mm"].append(h)
            fc = p["fc0_n_per_mm"][key] + p["kc_n_per_mm2"] * h + rng.normal(0, p["sd_n_per_mm"])
            ft = p["ft0_n_per_mm"][key] + p["kt_n_per_mm2"] * h + rng.normal(0, p["sd_n_per_mm"])
            table["fc_n_per_mm"].append(round(float(fc), 2))
            table["ft_n_per_mm"].append(round(float(ft), 2))
    return write_forces(path, table)


def _write_doe(folder: Path) -> list[Path]:
    """Subhas et al. Table 3 as a runs file and the group II spec (the paper's Eqs. 4-8)."""
    from honed.io.doe import paper_spec_path, read_paper_table3
    from honed.io.tables import write_table
    from honed.workflows._base import write_text

    folder.mkdir(parents=True, exist_ok=True)
    runs = write_table(folder / "runs.csv", read_paper_table3())
    spec = write_text(folder / "spec.toml", paper_spec_path("II").read_text(encoding="utf-8"))
    return [runs, spec]


def _readme(folder: Path) -> Path:
    from honed.workflows._base import write_text

    r, f, a = EXAMPLES["radii"], EXAMPLES["forces"], EXAMPLES["areal"]
    profiles = ", ".join(
        f"{name} (r = {o['radius_um']:g} µm, wedge {o['wedge_angle_deg']:g}°"
        + (f", K = {o['k_factor']:g}" if "k_factor" in o else "")
        + ")"
        for name, o in EXAMPLES["profiles"].items()
    )
    text = f"""honed example inputs (written by `honed examples`; the same bytes on every run)

probe/    Smith & Zheng Sec. 9 simulated (PLT_B noise of Table 1, seed 0): touch points
          (touch_calibration.csv, touch_moved.csv; tip radius 0.5 mm, offset 0,0,-120 mm),
          the localized artifact (artifact.csv), PLT readings (measurements.csv, and
          measurements_moved.csv after the move), the touch-probe planes after the move
          (reference_moved.csv), the true t and a (truth.json) and acceptance limits
          (LIMITS.toml: residual rms <= 5 µm, U(t) <= 50 µm, condition number <= 200).
doe/      Subhas et al. (2000) Table 3, 20 runs of the 2^(5-1) design with four centre
          points (runs.csv); the tolerance-group II optimization spec (spec.toml).
edge/profiles/
          synthetic hone profiles, 0.05 µm height noise: {profiles}; {a["file"]}: an areal
          scan, {a["rows"]} rows {a["row_spacing_um"]:g} µm apart of a r = {a["radius_um"]:g} µm hone.
edge/radii.csv
          {r["inserts"]} inserts x {r["edges"]} edges x {r["positions"]} positions x {r["scans"]} scans
          around {r["mean_um"]:g} µm; standard deviations insert {r["sd_insert_um"]:g}, edge
          {r["sd_edge_um"]:g}, position {r["sd_position_um"]:g}, scan {r["sd_scan_um"]:g} µm (seed {r["seed"]}).
edge/forces.csv
          {f["material"]}, edge radii {", ".join(f"{x:g}" for x in f["radii_um"])} µm: Fc = Fc0(r) + {f["kc_n_per_mm2"]:g}·h,
          Ft = Ft0(r) + {f["kt_n_per_mm2"]:g}·h [N/mm, h in mm], scatter sd {f["sd_n_per_mm"]:g} N/mm (seed {f["seed"]}).
"""
    return write_text(folder / "README.txt", text)


def examples(out: str | os.PathLike[str] = "examples") -> ExampleSet:
    """Write the example inputs of the README's command tour into ``out``.

    Parameters
    ----------
    out : path-like
        Folder to write (created if needed; files already there are replaced).

    Returns
    -------
    ExampleSet
        The folder and the files written (relative to it).

    Raises
    ------
    InputError
        ``out`` is a file, or a file is in the way of one of its folders.
    """
    from honed.workflows._base import make_folder, write_text
    from honed.workflows.probe import simulate

    folder = make_folder(out, purpose="the example files")
    p = EXAMPLES["probe"]
    files = [Path(f) for f in simulate(out=folder / "probe", probe=p["probe"], rng=p["seed"]).files]
    files.append(write_text(folder / "probe" / "LIMITS.toml", EXAMPLE_LIMITS))
    files += _write_doe(folder / "doe")
    files += _write_profiles(folder / "edge" / "profiles")
    files.append(_write_radii(folder / "edge" / "radii.csv"))
    files.append(_write_forces(folder / "edge" / "forces.csv"))
    files.append(_readme(folder))
    names = sorted(str(Path(f).relative_to(folder)) for f in files)
    return ExampleSet(folder=str(folder), files=names)
