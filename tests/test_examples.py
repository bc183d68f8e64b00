"""``tpjb examples`` lists and copies the bundled cases; a missing ``examples/...`` input says
how to get them; no help text points at a file the installed package lacks."""

import re
from pathlib import Path

import pytest

from tpjb.cli import COMMANDS, build_parser, main
from tpjb.errors import ConfigError
from tpjb.examples import CASES, FOLDER, path

BUNDLED = sorted(p.name for p in FOLDER.iterdir() if p.suffix in (".toml", ".json", ".npz"))


def test_the_table_is_the_bundled_files():
    assert sorted(CASES) == BUNDLED and len(BUNDLED) == 20
    assert path("test_rig_5pad_lop.toml") == FOLDER / "test_rig_5pad_lop.toml"
    with pytest.raises(ConfigError, match="no bundled file 'x.toml'"):
        path("x.toml")


def test_examples_lists_every_file_with_its_description(capsys):
    assert main(["examples"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert sorted(line.split()[0] for line in lines) == BUNDLED
    for line in lines:
        name, what = re.fullmatch(r"(\S+) +(\S.*)", line).groups()
        assert what == CASES[name]


def test_copy_is_byte_equal_and_never_overwrites(tmp_path, capsys):
    dest = tmp_path / "new" / "examples"  # parents created
    assert main(["examples", "--copy", str(dest)]) == 0
    assert capsys.readouterr().out == f"copied {len(BUNDLED)} files into {dest}\n"
    assert sorted(p.name for p in dest.iterdir()) == BUNDLED  # no temporary left behind
    for name in BUNDLED:
        assert (dest / name).read_bytes() == (FOLDER / name).read_bytes(), name
    # a second copy finds the first file there: one line, exit 2, nothing touched
    (dest / "test_rig_tehd.toml").write_text("mine")
    (dest / "test_rig_5pad_lop.toml").unlink()
    assert main(["examples", "--copy", str(dest)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err == (f"tpjb: error: examples --copy: {dest / 'test_rig_tehd.toml'} "
                                 "exists; nothing copied (copy into an empty folder, or move it "
                                 "away)\n")
    assert not (dest / "test_rig_5pad_lop.toml").exists()
    assert (dest / "test_rig_tehd.toml").read_text() == "mine"
    # a file where the folder should be
    (tmp_path / "f").write_text("")
    assert main(["examples", "--copy", str(tmp_path / "f")]) == 2
    assert capsys.readouterr().err == f"tpjb: error: examples --copy: {tmp_path / 'f'} exists " \
                                      "and is not a folder\n"


def test_copied_cases_run_as_the_docs_print_them(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["solve", "examples/test_rig_5pad_lop.toml", "--json"]) == 2
    assert capsys.readouterr().err == (
        "tpjb: error: config: file not found: examples/test_rig_5pad_lop.toml; the bundled "
        "cases: `tpjb examples --copy examples`\n")
    assert main(["laws", "show", "examples/x.json"]) == 2
    assert capsys.readouterr().err.endswith("; the bundled cases: `tpjb examples --copy examples`\n")
    assert main(["rom", "predict", "mine/x.npz", "--at", "a=1"]) == 2  # not examples/: no hint
    assert capsys.readouterr().err == "tpjb: error: rom: model file: file not found: mine/x.npz\n"
    assert main(["examples", "--copy", "examples"]) == 0
    capsys.readouterr()
    assert main(["solve", "examples/test_rig_5pad_lop.toml"]) == 0
    assert "eccentricity ratio" in capsys.readouterr().out


def _helps(parser):
    """Every help and description string of ``parser`` and its sub-parsers."""
    yield parser.description or ""
    for a in parser._actions:
        yield a.help or ""
        if isinstance(a.choices, dict):  # sub-commands
            for child in a.choices.values():
                yield from _helps(child)


def test_no_help_points_at_a_file_the_wheel_lacks():
    for name in COMMANDS:
        for text in _helps(build_parser(name)):
            assert not re.search(r"\b(docs|benchmarks|tests)/|\.md\b", text), (name, text)
    for module in sorted((Path(__file__).resolve().parents[1] / "tpjb" / "cli").glob("*.py")):
        # messages too: what a command raises names no repository path
        for text in re.findall(r'ConfigError\(f?"([^"]*)', module.read_text()):
            assert "docs/" not in text, (module.name, text)


def test_the_bundled_files_point_at_pages_and_sections_that_exist():
    root = Path(__file__).resolve().parents[1]
    for name in (n for n in BUNDLED if not n.endswith(".npz")):  # text files
        text = " ".join(line.lstrip("# ") for line in (FOLDER / name).read_text().splitlines())
        assert "README" not in text, name  # its sections move; the docs pages hold the detail
        for page, section in re.findall(r"docs/(\w+\.md)(?:, \"([^\"]+)\")?", text):
            headings = re.findall(r"^#+ (.*)$", (root / "docs" / page).read_text(), re.M)
            assert not section or section in headings, (name, page, section)
