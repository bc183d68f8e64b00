"""The key tables of docs/config.md, rendered from the readers' own specs (``tpjb.schema``):
every file kind's keys with their defaults and admissible values, so that the documentation
states the ranges the readers enforce.

``python -m tpjb.workflows.config_docs`` rewrites the block between the markers in
docs/config.md; ``--check`` only says whether it is current (exit 1 if not);
tests/test_config_docs.py keeps it so.
"""

from __future__ import annotations

import sys
from pathlib import Path

BEGIN = "<!-- BEGIN GENERATED KEY TABLES (python -m tpjb.workflows.config_docs) -->"
END = "<!-- END GENERATED KEY TABLES -->"
DOC = Path(__file__).resolve().parents[2] / "docs" / "config.md"


def file_kinds() -> list[tuple[str, list]]:
    """(file kind, [(table heading, Obj), ...]) of every file the toolkit reads."""
    from tpjb.fullmodel import config as case
    from tpjb.fullmodel.rotor import config as rotor
    from tpjb.surrogates.laws.file import CONSTANTS, LAWS_FILE
    from tpjb.surrogates.network import dynamics, network, optimise
    from tpjb.surrogates.network.components import BEARINGS, ELEMENTS
    from tpjb.training.space import PARAMETER, SPACE

    branch, bearing = network.BRANCH_KEYS["branch"], network.BRANCH_KEYS["bearing"]
    return [
        ("Bearing case (TOML)", [(f"[{k}]", t) for k, t in case.SECTIONS.items() if t is not None]),
        ("Rotor (TOML)", rotor.TABLES),
        ("Training space (TOML)", [("top level", SPACE), ("[parameters.NAME]", PARAMETER)]),
        ("Lube-oil network (TOML)", [
            ("[network]", network.NETWORK), ("[[node]]", network.NODE),
            *[(f'[[branch]] type = "{k}"', c.table(branch)) for k, c in ELEMENTS.items()],
            *[(f'[[bearing]] model = "{k}"', c.table(bearing)) for k, c in BEARINGS.items()],
            ("[[accumulator]]", network.ACCUMULATOR), ("[[case]]", network.CASE),
            ("[simulate]", dynamics.SIMULATE), ("[[simulate.event]]", dynamics.EVENT),
            ("[optimise]", optimise.OPTIMISE), ("[optimise.limits]", optimise.LIMITS)]),
        ("Heuristic laws (JSON, written by `tpjb laws fit`)",
         [("top level", LAWS_FILE), ("constants", CONSTANTS)]),
    ]


def render() -> str:
    """The generated block, markers included."""
    from tpjb.schema import markdown

    parts = [BEGIN, "",
             "Generated from the readers' specs: every key each file admits, its default "
             "(\"required\": no default; \"optional\": absent unless given) and what is "
             "admissible. A key not listed is refused, named as typed with the closest "
             "admissible key suggested.", ""]
    for kind, tables in file_kinds():
        parts += [f"### {kind}", "", markdown(tables)]
    return "\n".join(parts) + END


def current(text: str) -> str:
    """``text`` (docs/config.md) with its generated block rendered anew."""
    head, rest = text.split(BEGIN, 1)
    return head + render() + rest.split(END, 1)[1]


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    text = DOC.read_text(encoding="utf-8")
    new = current(text)
    if "--check" in argv:
        print("docs/config.md: key tables " + ("current" if new == text else "out of date"))
        return 0 if new == text else 1
    DOC.write_text(new, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
