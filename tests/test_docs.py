"""README.md and every page of the documentation site (docs/) run as written.

Each page (README.md, docs/**/*.md but the drafts) is checked on its own:

* Every ```python block runs, in the order of the page, in one namespace per page (a page's
  snippets build on each other; pages do not share names), in a temporary working directory.
  A block whose first line is ``# not run: <reason>`` is left out (for snippets that need a
  cluster, a robot or a recording; use it sparingly: at most two per page).
* Every value a ``# -> ...`` comment states is compared with what the expression on that line
  computes (the comment stands on the expression's last line or on the line after it; for
  ``print(...)`` the printed arguments): the numbers (and True/False) of the comment, in order,
  against the numbers of the value (tuples, lists and arrays flattened; strings skipped), each to
  the precision it is written with (1.876 means 1.8755 <= x < 1.8765).
* Every table row a block prints (a line starting with "| ") is a line of the page, and the
  page's table holding it has no other rows: a table printed by a snippet is that snippet's output.
* Every line of the page's ```sh blocks that call ``limit-check`` runs, in the order of the page
  (``.venv/bin/limit-check`` as the page writes it, from a temporary directory of the page's own
  that links ``.venv`` and ``examples``): exit status 0 (feasible) or 1 (a violation, which the
  output states: a violation, or a saturated motor torque of a simulation), never bad input (2)
  or an internal error (3). An sh block whose first line is ``# not run: <reason>`` is left out
  (a cluster of your own, a recording).

The site itself is built by ``make docs`` (``mkdocs build --strict``: a broken link, anchor or
docstring reference is an error); the API pages are checked here to name every public name of
every public module (each package's ``__all__``), and to be the pages of the navigation.
"""

from __future__ import annotations

import ast
import io
import os
import re
import subprocess
import sys
import tokenize
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
DOCS = ROOT / "docs"
NOT_RUN = "# not run:"
STATED = "# ->"
COMMAND = ".venv/bin/limit-check"
# a simulation whose motor torque saturated (limit-check simulate: exit 1), as table or JSON
SATURATED = re.compile(r"^motor torque saturated .*\byes\b|\"saturated\": true", re.MULTILINE)
NUMBER = re.compile(r"(?<![\w.^])[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?(?![\w.])|\b(?:True|False)\b")



@dataclass(frozen=True)
class Block:
    language: str
    line: int  # page line of the first code line
    code: str

    @property
    def skipped(self) -> bool:
        return self.code.lstrip().startswith(NOT_RUN)


def blocks(text: str, name: str = "the page") -> list[Block]:
    """The fenced code blocks of a Markdown text (fences at the start of a line)."""
    found, language, start, lines = [], None, 0, []
    for number, line in enumerate(text.splitlines(), 1):
        if line.startswith("```"):
            if language is None:
                language, start, lines = line[3:].strip() or "text", number + 1, []
            else:
                found.append(Block(language, start, "\n".join(lines) + "\n"))
                language = None
        elif language is not None:
            lines.append(line)
    assert language is None, f"{name} has an unclosed code block"
    return found


@dataclass(frozen=True)
class Page:
    """A Markdown page whose snippets run: README.md or a page of docs/."""

    path: Path

    @property
    def name(self) -> str:
        return self.path.relative_to(ROOT).as_posix()

    @property
    def text(self) -> str:
        return self.path.read_text()

    @property
    def blocks(self) -> list[Block]:
        return blocks(self.text, self.name)

    @property
    def python(self) -> list[Block]:
        return [b for b in self.blocks if b.language == "python"]

    @property
    def shell(self) -> list[Block]:
        return [b for b in self.blocks if b.language == "sh" and "limit-check" in b.code]

    def __str__(self) -> str:
        return self.name


PAGES = [Page(README)] + [Page(path) for path in sorted(DOCS.rglob("*.md")) if "drafts" not in path.parts]
PYTHON_PAGES = [page for page in PAGES if page.python]
SHELL_PAGES = [page for page in PAGES if page.shell]


# ---------------------------------------------------------------------------------------
# python blocks


def stated_values(code: str) -> dict[int, str]:
    """Line -> the text after ``# ->`` of the comments of a block."""
    out = {}
    for token in tokenize.generate_tokens(io.StringIO(code).readline):
        if token.type == tokenize.COMMENT and token.string.startswith(STATED):
            out[token.start[0]] = token.string[len(STATED):].strip()
    return out


def instrument(code: str, filename: str, record: list) -> ast.Module:
    """The block with every expression that a ``# ->`` comment describes wrapped so that its
    value (for print: its arguments) is appended to ``record`` as (line, statement, value)."""
    tree = ast.parse(code, filename)
    stated = stated_values(code)
    lines = code.splitlines()
    claimed = set()
    for index, node in enumerate(tree.body):
        if not isinstance(node, ast.Expr):
            continue
        end = node.end_lineno
        after = end + 1 if end < len(lines) and lines[end].strip().startswith(STATED) else None
        line = end if end in stated else after
        if line is None:
            continue
        claimed.add(line)
        call = node.value
        is_print = isinstance(call, ast.Call) and isinstance(call.func, ast.Name) and call.func.id == "print"
        wrapper = "__readme_print__" if is_print else "__readme_value__"
        arguments = call.args if is_print else [call]
        keywords = call.keywords if is_print else []
        new = ast.Call(ast.Name(wrapper, ast.Load()),
                       [ast.Constant(line), ast.Constant(ast.get_source_segment(code, node))] + arguments,
                       keywords)
        tree.body[index] = ast.copy_location(ast.Expr(new), node)
    unclaimed = set(stated) - claimed
    assert not unclaimed, f"{filename}: '# ->' comments on lines {sorted(unclaimed)} describe no expression"
    return ast.fix_missing_locations(tree)


def leaves(value) -> list:
    """The numbers (and bools) of a value, flattened in order; strings and other objects skipped."""
    if isinstance(value, (bool, np.bool_)):
        return [bool(value)]
    if isinstance(value, (int, float, np.integer, np.floating)):
        return [float(value)]
    if isinstance(value, np.ndarray):
        return [x for item in value.ravel().tolist() for x in leaves(item)]
    if isinstance(value, (tuple, list)):
        return [x for item in value for x in leaves(item)]
    return []


def matches(stated: str, actual) -> bool:
    """``actual`` written with the precision of ``stated``."""
    if stated in ("True", "False"):
        return isinstance(actual, bool) and actual == (stated == "True")
    if isinstance(actual, bool):
        return False
    mantissa = stated.lower().split("e")[0]
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    exponent = int(stated.lower().split("e")[1]) if "e" in stated.lower() else 0
    step = 10.0 ** (exponent - decimals)
    return abs(actual - float(stated)) <= 0.5 * step * (1 + 1e-9) + 1e-12 * abs(actual)


def check_values(record: list, code_lines: dict[int, str], block: Block, name: str = "README.md") -> list[str]:
    problems = []
    for line, source, value in record:
        stated = NUMBER.findall(code_lines[line])
        actual = leaves(value)
        where = f"{name}:{block.line + line - 1}: {source!r}"
        if len(stated) != len(actual):
            problems.append(f"{where} states {stated}, computes {actual}")
        elif not all(matches(s, a) for s, a in zip(stated, actual)):
            problems.append(f"{where} states {stated}, computes {[float(f'{a:.6g}') for a in actual]}")
    return problems


def tables_holding(text: str, rows: list[str]) -> list[list[str]]:
    """The tables of a page (their data rows) that contain any of ``rows``."""
    lines = text.splitlines()
    tables, current = [], []
    for line in lines + [""]:
        if line.startswith("|"):
            current.append(line)
        elif current:
            tables.append(current[2:])  # header and separator
            current = []
    return [t for t in tables if set(t) & set(rows)]


@pytest.mark.slow  # plans, checks and simulations
@pytest.mark.parametrize("page", PYTHON_PAGES, ids=str)
def test_python_snippets_run_as_written(page, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    record: list = []

    def value(line, source, result):
        record.append((line, source, result))
        return result

    def printed(line, source, *args, **kwargs):
        record.append((line, source, args))
        print(*args, **kwargs)

    namespace = {"__name__": "__docs__", "__readme_value__": value, "__readme_print__": printed}
    text = page.text
    lines = text.splitlines()
    problems, skipped = [], []
    for block in page.python:
        if block.skipped:
            reason = block.code.lstrip()[len(NOT_RUN):].splitlines()[0].strip()
            assert reason, f"{page}:{block.line}: '# not run:' needs a reason"
            skipped.append(block.line)
            continue
        record.clear()
        tree = instrument(block.code, f"{page}:{block.line}", record)
        # line numbers of the compiled block are the page's lines
        ast.increment_lineno(tree, block.line - 1)
        exec(compile(tree, page.name, "exec"), namespace)
        output = capsys.readouterr().out
        comments = {line: text for line, text in stated_values(block.code).items()}
        problems += check_values(record, comments, block, page.name)
        rows = [line for line in output.splitlines() if line.startswith("| ")]
        for row in rows:
            if row not in lines:
                problems.append(f"{page}:{block.line}: prints the table row {row!r}, which the page lacks")
        for table in tables_holding(text, rows):
            extra = [row for row in table if row not in rows]
            if extra:
                problems.append(f"{page}:{block.line}: the page's table has rows the snippet does "
                                f"not print: {extra}")
    assert not problems, "\n".join(problems)
    assert len(skipped) <= 2, f"{page}: '# not run:' is for the rare snippet that cannot run here: {skipped}"


# ---------------------------------------------------------------------------------------
# sh blocks


def commands(block: Block) -> list[tuple[int, str]]:
    """(page line, command) of the command lines of an sh block."""
    out = []
    for offset, line in enumerate(block.code.splitlines()):
        if line.strip() and not line.lstrip().startswith("#"):
            out.append((block.line + offset, line.strip()))
    return out


@pytest.mark.slow  # command-line runs
@pytest.mark.parametrize("page", SHELL_PAGES, ids=str)
def test_shell_commands_run_as_written(page, tmp_path):
    for block in page.shell:
        for line, command in commands(block):
            if "limit-check" in command:
                assert command.startswith(COMMAND + " "), (
                    f"{page}:{line}: call the installed command as {COMMAND}: {command}")
    (tmp_path / ".venv").symlink_to(Path(sys.prefix), target_is_directory=True)
    (tmp_path / "examples").symlink_to(ROOT / "examples", target_is_directory=True)
    env = {**os.environ, "MPLBACKEND": "Agg"}
    results = []
    for block in page.shell:
        if block.skipped:
            reason = block.code.lstrip()[len(NOT_RUN):].splitlines()[0].strip()
            assert reason, f"{page}:{block.line}: '# not run:' needs a reason"
            continue
        for line, command in commands(block):
            results.append((line, command, subprocess.run(["bash", "-c", command], cwd=tmp_path, env=env,
                                                          capture_output=True, text=True, timeout=600)))
    assert results
    problems = []
    for line, command, done in results:
        where = f"{page}:{line}: {command}\n  exit {done.returncode}: {done.stderr.strip()[-400:]}"
        if done.returncode not in (0, 1) or "error:" in done.stderr:
            problems.append(where)
        elif done.returncode == 1 and not ("VIOLATED" in done.stdout or '"feasible": false' in done.stdout
                                           or "infeasible" in done.stderr or SATURATED.search(done.stdout)):
            problems.append(where + " (exit 1 without a stated violation)")
    assert not problems, "\n".join(problems)
    # the files the commands name were written, where they were told to
    for _, command, _ in results:
        for option in ("--export", "--plot", "--html"):
            if f" {option} " in command:
                name = command.split(f" {option} ")[1].split()[0]
                assert (tmp_path / name).stat().st_size > 0, (command, name)


def test_the_runner_sees_values_and_markers():
    """The machinery is not vacuous: stated values are found and compared, markers honoured."""
    assert matches("1.876", 1.87551) and matches("1.876", 1.8765) and not matches("1.876", 1.87549)
    assert not matches("1.876", 1.8766)
    assert matches("7", 7.0) and not matches("7", 8.0) and matches("True", True) and not matches("1", True)
    assert matches("2e-10", 2.4e-10) and not matches("2e-10", 3e-10)
    assert NUMBER.findall("-> 7, ['a1', ..., 'a7'], C^15 and 1.5e-3") == ["7", "1.5e-3"]
    record: list = []
    code = "x = (1.0, 2)\nx  # -> 1.0, 2\nprint(3.14159)\n# -> 3.14\n"
    tree = instrument(code, "t", record)
    exec(compile(tree, "t", "exec"), {"__readme_value__": lambda line, s, v: record.append((line, s, v)) or v,
                                       "__readme_print__": lambda line, s, *a: record.append((line, s, a))})
    assert [(line, value) for line, _, value in record] == [(2, (1.0, 2)), (4, (3.14159,))]
    block = Block("python", 1, code)
    assert not check_values(record, stated_values(code), block)
    assert check_values([(2, "x", (1.0, 3))], stated_values(code), block)
    assert Block("python", 1, "# not run: needs a robot\nx = 1\n").skipped
    # the pages' python and limit-check blocks are found, and they state values that are compared
    assert Page(README) in PYTHON_PAGES and Page(README) in SHELL_PAGES
    assert sum(len(page.python) for page in PAGES) >= 20 and sum(len(page.shell) for page in PAGES) >= 8
    assert sum(len(stated_values(b.code)) for page in PAGES for b in page.python if not b.skipped) >= 25


# ---------------------------------------------------------------------------------------
# the pages themselves

API_PAGES = {"planner": "api/planner.md", "planner.trajectories": "api/trajectories.md",
             "planner.samples": "api/samples.md", "planner.limits": "api/limits.md",
             "planner.planning": "api/planning.md", "planner.planning.poses": "api/planning.md",
             "planner.simulation": "api/simulation.md", "planner.io": "api/io.md",
             "planner.io.outputs": "api/outputs.md", "planner.batch": "api/batch.md",
             "planner.plotting": "api/plots.md", "planner.motion_page": "api/plots.md",
             "dynamics": "api/dynamics.md", "dynamics.drives": "api/drives.md",
             "dynamics.drake_systems": "api/drake_systems.md", "dynamics.rotor_plant": "api/verification.md",
             "dynamics.verification": "api/verification.md", "models": "api/models.md"}
# the public modules of the packages (every name of their __all__ on an API page); a module
# that is not here has no public names of its own (its package exports them)
PUBLIC_MODULES = set(API_PAGES)


@pytest.mark.parametrize("module", sorted(API_PAGES))
def test_api_pages_name_every_public_name(module):
    """Each API page renders (``::: module.name``) every name of its module's ``__all__``, and
    nothing that is not public there."""
    import importlib

    public = set(importlib.import_module(module).__all__)
    text = (DOCS / API_PAGES[module]).read_text()
    rendered = {name for name in re.findall(rf"^::: {re.escape(module)}\.(\w+)$", text, re.MULTILINE)
                if f"{module}.{name}" not in API_PAGES}  # a submodule's own section
    assert public - rendered == set(), f"{API_PAGES[module]} lacks {sorted(public - rendered)}"
    assert rendered - public == set(), f"{API_PAGES[module]} renders non-public {sorted(rendered - public)}"


def test_every_api_page_is_in_the_navigation():
    """The API pages are the ones mkdocs.yml lists, and every package with an ``__all__`` of
    its own has its page."""
    import importlib

    listed = set(re.findall(r"(api/\w+\.md)", (ROOT / "mkdocs.yml").read_text()))
    assert listed == {p.relative_to(DOCS).as_posix() for p in (DOCS / "api").glob("*.md")}
    assert set(API_PAGES.values()) == listed
    packages = [p.parent for top in ("planner", "dynamics", "models") for p in (ROOT / top).rglob("__init__.py")]
    names = {".".join(p.relative_to(ROOT).parts) for p in packages}
    unlisted = {n for n in names if hasattr(importlib.import_module(n), "__all__")} - PUBLIC_MODULES
    assert not unlisted, f"packages without an API page: {sorted(unlisted)} (add them to API_PAGES)"


def test_readme_is_a_front_door():
    """README.md stays short (the documentation lives in docs/), and every link of it to a file
    of the repository names one that exists."""
    text = README.read_text()
    assert len(text.splitlines()) <= 150, "README.md: at most 150 lines; the rest belongs in docs/"
    targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text)
    local = [t for t in targets if "://" not in t]
    assert local, "README.md links to no documentation page"
    missing = [t for t in local if not (ROOT / t).exists()]
    assert not missing, f"README.md links to missing files: {missing}"


def test_lists_follow_a_blank_line():
    """Python-Markdown (the site's renderer) reads a list that directly follows a paragraph line
    as part of the paragraph; GitHub does not. Every list of a page starts after a blank line."""
    item = re.compile(r"^(- |\d+\. )")
    problems = []
    for page in PAGES[1:]:
        inside, previous, in_list = False, "", False
        for number, line in enumerate(page.text.splitlines(), 1):
            if line.startswith("```"):
                inside, previous = not inside, line
                continue
            if inside:
                continue
            if item.match(line):
                if previous.strip() and not in_list:
                    problems.append(f"{page}:{number}: {line[:60]}")
                in_list = True
            elif not line.startswith(" "):
                in_list = False
            previous = line
    assert not problems, "a blank line is missing before these lists:\n" + "\n".join(problems)
