"""The docs name only files that exist: every repository path in the README, the docs and the model notes (the
changelog, which is history, may name what has gone). A build output is named as such, on the line of the
command that makes it (``make -C firmware stm32   # -> firmware/build/inchworm_fw.elf``): it need not exist,
but the folder's Makefile must have a rule that makes it."""

from __future__ import annotations

import builtins
import dataclasses
import importlib
import importlib.util
import inspect
import json
import pkgutil
import re
import typing
from pathlib import Path
from types import ModuleType

import pytest

import inchworm_mj
from inchworm_mj.cli import main
from inchworm_mj.control.settings import ControlSettings
from inchworm_mj.core.params import SECTIONS, Params

ROOT = Path(__file__).parents[1]
DOCS = [ROOT / "README.md", ROOT / "models" / "README.md", ROOT / "renders" / "README.md",
        ROOT / "firmware" / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
PATH = re.compile(r"(?<![\w/.-])((?:docs|models|inchworm_mj|benchmarks|tests|firmware|renders|\.ci)/[\w./-]*\w)")
MAKES = re.compile(r"\bmake -C ([\w./-]+)\b[^#\n]*#\s*->\s*([^\n]*)")
VARIABLE = re.compile(r"^(\w+)\s*\??=\s*(\S+)\s*$", re.MULTILINE)
RULE = re.compile(r"^([^\s#=:][^=:\n]*):(?!=)", re.MULTILINE)


def named_paths(text: str) -> set[str]:
    """Repository paths a text names (``docs/friction.md``, ``inchworm_mj/core/sma/limits.py``, ``models/``)."""
    return {m.group(1) for m in PATH.finditer(text)}


def test_the_path_finder_finds_paths() -> None:
    assert named_paths("see docs/friction.md, `inchworm_mj/core/sma/limits.py` and DIR/summary.json") == {
        "docs/friction.md", "inchworm_mj/core/sma/limits.py"}


def build_outputs(text: str) -> dict[str, str]:
    """The build outputs a text names as such, each with the folder whose Makefile makes it: the paths after
    ``# ->`` on a line that runs ``make -C FOLDER``."""
    return {path: folder for m in MAKES.finditer(text) for folder in [m.group(1)] for path in named_paths(m.group(2))}


def makefile_targets(makefile: Path) -> set[str]:
    """The files a Makefile's rules make, relative to its folder, simple ``$(VARIABLE)``s expanded."""
    text = makefile.read_text(encoding="utf-8")
    variables = dict(VARIABLE.findall(text))
    targets = set()
    for m in RULE.finditer(text):
        for target in m.group(1).split():
            targets.add(re.sub(r"\$\((\w+)\)", lambda v: variables.get(v.group(1), v.group(0)), target))
    return targets


def test_a_build_output_is_told_from_a_missing_file(tmp_path: Path) -> None:
    (tmp_path / "Makefile").write_text("BUILD = out\nall: $(BUILD)/fw.bin\n$(BUILD)/fw.bin: main.c\n\tcc main.c\n")
    assert makefile_targets(tmp_path / "Makefile") == {"all", "out/fw.bin"}
    text = "    make -C firmware all   # -> firmware/out/fw.bin, firmware/out/fw.map\nsee firmware/out/fw.hex\n"
    assert build_outputs(text) == {"firmware/out/fw.bin": "firmware", "firmware/out/fw.map": "firmware"}
    assert build_outputs("make -C firmware all writes firmware/out/fw.bin") == {}  # not marked: a plain path
    assert unmade_outputs("make -C firmware stm32  # -> firmware/build/inchworm_fw.bin, firmware/build/fw.hex") == [
        "firmware/build/fw.hex"]


def unmade_outputs(text: str) -> list[str]:
    """The build outputs a text names that no rule of their folder's Makefile makes."""
    return sorted(path for path, folder in build_outputs(text).items()
                  if not (ROOT / folder / "Makefile").exists()
                  or Path(path).relative_to(folder).as_posix() not in makefile_targets(ROOT / folder / "Makefile"))


@pytest.mark.parametrize("doc", [d for d in DOCS if d.exists()], ids=lambda d: str(d.relative_to(ROOT)))
def test_every_path_a_doc_names_exists(doc: Path) -> None:
    text = doc.read_text(encoding="utf-8")
    built = build_outputs(text)
    missing = sorted(p for p in named_paths(text) - set(built) if not (ROOT / p).exists() and not any(ROOT.glob(p)))
    assert not missing, f"{doc.relative_to(ROOT)} names files that are not in the repository: {missing}"
    unmade = unmade_outputs(text)
    assert not unmade, f"{doc.relative_to(ROOT)} names build outputs that no Makefile rule makes: {unmade}"


def listed_keys(text: str, name: str) -> list[str]:
    """The keys the README's bullet for ``DIR/<name>`` lists: the comma-separated names in backticks outside the
    parentheses (which explain them)."""
    item = re.search(rf"^- `DIR/{re.escape(name)}`:(.*?)(?=^\S|^- |\Z)", text, re.MULTILINE | re.DOTALL)
    assert item, f"README.md has no bullet for DIR/{name}"
    body = item.group(1)
    while (bare := re.sub(r"\([^()]*\)", "", body)) != body:
        body = bare
    return [key.strip() for group in re.findall(r"`([^`]*)`", body) for key in group.split(",")]


def test_the_key_lister_reads_a_bullet() -> None:
    text = "- `DIR/a.json`: `x, y` (about `z`, or `w` (`v`)), `u`\n  (more), `t`\n- `DIR/b.csv`: `s`\n"
    assert listed_keys(text, "a.json") == ["x", "y", "u", "t"]
    assert listed_keys(text, "b.csv") == ["s"]


def test_the_readme_lists_the_keys_a_run_writes(tmp_path: Path) -> None:
    """README's ``DIR/summary.json`` bullet names every key ``simulate`` writes, in the file's order."""
    assert main(["simulate", "--cycles", "1", "--period", "20", "--quiet", "--out", str(tmp_path)]) == 0
    written = list(json.loads((tmp_path / "summary.json").read_text()))
    assert listed_keys((ROOT / "README.md").read_text(encoding="utf-8"), "summary.json") == written


# -- module docstrings name what exists -------------------------------------------------------------
NAMED = re.compile(r":(?:func|meth|class|mod|data|attr|exc|obj):`~?([^`]+)`|``([^`]+)``")
DOTTED = re.compile(r"^\.?[A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*(?:\(\))?$")
FILE_SUFFIXES = {"csv", "json", "png", "gif", "mp4", "xml", "toml", "md", "py", "txt", "h", "c", "elf", "bin", "so"}
PLACEHOLDERS = {"section.key", "surfaces.NAME.key"}  # a docstring's name for any TOML key
TABLES = {**{name: cls for name, cls in SECTIONS.items()},
          **typing.get_type_hints(ControlSettings), "params": Params}


def _fields(cls) -> set[str]:
    names = {f.name for f in dataclasses.fields(cls)} if dataclasses.is_dataclass(cls) else set()
    return names | {n[:-2] + "_c" for n in names if n.endswith("_k")}  # TOML keys in degrees C


def _has(obj: object, name: str) -> bool:
    """An attribute, a field, an instance attribute its class sets (``self.name =``) or a parameter."""
    if hasattr(obj, name) or name in _fields(obj) or name in getattr(obj, "__annotations__", {}):
        return True
    try:
        if inspect.isclass(obj):
            return re.search(rf"\bself\.{name}\b\s*(?::[^=\n]*)?=", inspect.getsource(obj)) is not None
        return callable(obj) and name in inspect.signature(obj).parameters
    except (OSError, TypeError, ValueError):
        return False


def _walk(obj: object, rest: list[str]) -> bool:
    for k, name in enumerate(rest):
        if not _has(obj, name):
            return False
        if not hasattr(obj, name):
            return k == len(rest) - 1  # a field, an instance attribute or a parameter ends the chain
        obj = getattr(obj, name)
    return True


def _importable(name: str) -> ModuleType | None:
    try:
        return importlib.import_module(name)
    except ImportError:
        return None


def name_exists(module: ModuleType, name: str) -> bool:
    """Whether a name a module's docstring gives resolves: in the module, a module of the package (relative ones
    from the module's package), an installed module, another module's global, or a TOML key (``spring.max_temp_c``,
    ``gait.cycles``)."""
    name = name.removesuffix("()")
    package = module.__name__ if hasattr(module, "__path__") else module.__name__.rpartition(".")[0]
    if name.startswith("."):
        name = package + name
    parts = name.split(".")
    if len(parts) == 2 and parts[0] in TABLES and parts[1] in _fields(TABLES[parts[0]]):
        return True
    scopes = [vars(module), vars(builtins)] + [vars(m) for m in package_modules()]
    if any(parts[0] in scope and _walk(scope[parts[0]], parts[1:]) for scope in scopes):
        return True
    for prefix in ("", "inchworm_mj.", package + "."):
        for k in range(len(parts), 0, -1):
            if (found := _importable(prefix + ".".join(parts[:k]))) is not None:
                if _walk(found, parts[k:]):
                    return True
                break
    return False


def package_modules() -> list[ModuleType]:
    """The package's Python modules (not the plugin library, inchworm_mj/plugin/*.so, which pkgutil also lists: a
    shared library's name is an extension module's)."""
    names = ["inchworm_mj"] + [m.name for m in pkgutil.walk_packages(inchworm_mj.__path__, "inchworm_mj.")]
    return [importlib.import_module(name) for name in names if importlib.util.find_spec(name).origin.endswith(".py")]


def docstring_names(doc: str) -> list[str]:
    """The Python names a docstring gives: every Sphinx role's target, and each double-backticked dotted name or
    call (``contact.sma_step_s``, ``run()``); file names and the placeholders are left out."""
    names = []
    for m in NAMED.finditer(doc):
        name = (m.group(1) or m.group(2)).strip()
        if not DOTTED.match(name) or name in PLACEHOLDERS or name.rpartition(".")[2] in FILE_SUFFIXES:
            continue
        if m.group(1) is not None or "." in name or name.endswith("()"):
            names.append(name)
    return names


def test_the_docstring_name_check_tells_gone_names() -> None:
    from inchworm_mj.core.sma import model

    assert docstring_names(":func:`kinetics.transform` and ``spring.max_temp_c``, ``summary.json``, ``--out``, "
                           "``square``, ``update()``") == ["kinetics.transform", "spring.max_temp_c", "update()"]
    for name in ("kinetics.heating_progress", "SmaModel.step", "inchworm_mj.core.sim.Simulation", "spring.max_temp_c",
                 "gait.cycles", "params.drive", "math.pi", "Simulation.advance_to", "Sleeve.surface_m2"):
        assert name_exists(model, name), name
    for name in ("kinetics.TransformationTemps", "SmaModel.force_line", "spring.max_temp_f", "nothing_here()",
                 "params.nothing"):
        assert not name_exists(model, name), name


def test_each_module_docstring_names_what_exists() -> None:
    gone = [f"{m.__name__}: {name}" for m in package_modules() for name in docstring_names(m.__doc__ or "")
            if not name_exists(m, name)]
    assert gone == []


def tabled_modules(text: str) -> set[str]:
    """The modules docs/architecture.md's module table names: ``x.py`` in a row's first cell, and in the row of a
    package ``pkg/`` each ``y.py`` of its job (as ``pkg.y``)."""
    table = text.split("\n## Modules\n", 1)[1].split("\n## ", 1)[0]
    found = set()
    for line in table.splitlines():
        cells = line.split("|")
        if len(cells) < 4 or not cells[1].strip().startswith("`"):
            continue
        for name in re.findall(r"`([^`]+)`", cells[1]):
            if name.endswith(".py"):
                found.add(name[:-3].replace("/", "."))
            elif name.endswith("/"):
                found |= {f"{name[:-1].replace('/', '.')}.{job[:-3]}" for job in re.findall(r"`([\w]+\.py)`", cells[2])}
    return found


def test_the_module_table_lists_every_module() -> None:
    assert tabled_modules("x\n## Modules\n| m | j |\n|---|---|\n| `a.py`, `b.py` | job |\n"
                          "| `p/` | `c.py` does, `d.py` (`e.py`) |\n## Next\n| `z.py` | |\n") == {
        "a", "b", "p.c", "p.d", "p.e"}
    modules = {m.__name__.removeprefix("inchworm_mj.") for m in package_modules()
               if m.__name__ != "inchworm_mj" and not hasattr(m, "__path__")}
    tabled = tabled_modules((ROOT / "docs" / "architecture.md").read_text(encoding="utf-8"))
    assert sorted(modules - tabled) == [], "modules docs/architecture.md's table leaves out"
    assert sorted(tabled - modules) == [], "modules docs/architecture.md's table names that are not there"
