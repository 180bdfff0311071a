"""Named HeadFusion systems of the thesis's comparisons (§3.6.5, Tab. 3.2-3.6) as presets of the
tracker's component flags.

``variant: <name>`` in ``conf/headpose/*.yaml`` selects a preset; any flag set explicitly (not null) in the
config overrides the preset, so ``variant=headfusion use_klt=false`` equals ``variant=no_klt``.

| variant | what (thesis) |
| --- | --- |
| mean_shape | ICP on the 3DMM mean shape only (no fitting, no reconstruction) |
| 3dmm | online 3DMM fitting with Laplacian bases and symmetry, no reconstruction |
| sfm_id | identity bases only (no Laplacian), no reconstruction — FWH-ID's role |
| sfm_exp | sfm_id + the 6 SFM expression blendshapes — FWH-EXP's role |
| fhm | reconstruction-only head model after the first ``fhm_init_frames`` (25) frames |
| headfusion | the proposed system: fitting (Lap + Sym), KLT, reconstruction, pose bias correction |
| no_correction, no_klt, no_sym, no_fitting, no_klt_lap_sym | headfusion without the named parts (Tab. 3.5-3.6) |

``eta`` (0.5 / 1.0 / 1.5) and the stiffness factor ``c`` are separate numeric keys, not variants.
"""

from __future__ import annotations

from nodgaze.core.errors import ConfigError

__all__ = ["FLAGS", "VARIANTS", "resolve_variant"]

FLAGS = ("use_fitting", "use_laplacian", "use_symmetry", "use_expressions", "use_reconstruction",
         "use_correction", "use_klt", "fhm")

_HEADFUSION = dict(use_fitting=True, use_laplacian=True, use_symmetry=True, use_expressions=False,
                   use_reconstruction=True, use_correction=True, use_klt=True, fhm=False)
_NO_RECON = dict(use_reconstruction=False, use_correction=False)

VARIANTS: dict[str, dict[str, bool]] = {
    "mean_shape": {**_HEADFUSION, **_NO_RECON, "use_fitting": False, "use_laplacian": False, "use_symmetry": False},
    "3dmm": {**_HEADFUSION, **_NO_RECON},
    "sfm_id": {**_HEADFUSION, **_NO_RECON, "use_laplacian": False},
    "sfm_exp": {**_HEADFUSION, **_NO_RECON, "use_laplacian": False, "use_expressions": True},
    "fhm": {**_HEADFUSION, "use_correction": False, "fhm": True},
    "headfusion": dict(_HEADFUSION),
    "no_correction": {**_HEADFUSION, "use_correction": False},
    "no_klt": {**_HEADFUSION, "use_klt": False},
    "no_sym": {**_HEADFUSION, "use_symmetry": False},
    "no_fitting": {**_HEADFUSION, "use_fitting": False},
    "no_klt_lap_sym": {**_HEADFUSION, "use_klt": False, "use_laplacian": False, "use_symmetry": False},
}


def resolve_variant(name: str, overrides: dict | None = None) -> dict[str, bool]:
    """The component flags of variant ``name`` with the non-None entries of ``overrides`` applied."""
    if name not in VARIANTS:
        raise ConfigError("headpose.variant", f"unknown variant {name!r}; one of {', '.join(VARIANTS)}")
    flags = dict(VARIANTS[name])
    for key, value in (overrides or {}).items():
        if key not in FLAGS:
            raise ConfigError(f"headpose.{key}", f"not a component flag ({', '.join(FLAGS)})")
        if value is not None:
            if not isinstance(value, bool):
                raise ConfigError(f"headpose.{key}", f"must be true, false or null, got {value!r}")
            flags[key] = value
    return flags
