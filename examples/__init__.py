"""The bundled example cases, shipped as package data so that an installed ``tpjb`` (and
``tpjb demo``) finds them: ``tpjb.examples.path("test_rig_5pad_lop.toml")``."""

from pathlib import Path

FOLDER = Path(__file__).resolve().parent


def path(name: str) -> Path:
    """The bundled file ``name`` (e.g. ``"gejb200m05_space.toml"``)."""
    p = FOLDER / name
    if not p.is_file():
        from tpjb.errors import ConfigError

        raise ConfigError(f"examples: no bundled file {name!r} (have: "
                          f"{', '.join(sorted(f.name for f in FOLDER.iterdir() if f.suffix in ('.toml', '.json')))})")
    return p
