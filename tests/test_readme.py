"""README.md runs as written.

* Every ```python block runs, in the order of the file, in one namespace (the snippets build on
  each other, as the README says), in a temporary working directory. A block whose first line
  is ``# not run: <reason>`` is left out (for snippets that need a cluster, a robot or a
  recording; use it sparingly).
* Every value a ``# -> ...`` comment states is compared with what the expression on that line
  computes (the comment stands on the expression's last line or on the line after it; for
  ``print(...)`` the printed arguments): the numbers (and True/False) of the comment, in order,
  against the numbers of the value (tuples, lists and arrays flattened; strings skipped), each to
  the precision it is written with (1.876 means 1.8755 <= x < 1.8765).
* Every table row a block prints (a line starting with "| ") is a line of the README, and the
  README's table holding it has no other rows: a table printed by a snippet is that snippet's output.
* Every line of the ```sh blocks that call ``limit-check`` runs (``.venv/bin/limit-check`` as the
  README writes it, from a temporary directory that links ``.venv`` and ``examples``): exit
  status 0 (feasible) or 1 (a violation, which the output states), never bad input (2) or an
  internal error (3).
"""

from __future__ import annotations

import ast
import io
import os
import re
import subprocess
import sys
import threading
import tokenize
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
NOT_RUN = "# not run:"
STATED = "# ->"
COMMAND = ".venv/bin/limit-check"
NUMBER = re.compile(r"(?<![\w.^])[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?(?![\w.])|\b(?:True|False)\b")



@dataclass(frozen=True)
class Block:
    language: str
    line: int  # README line of the first code line
    code: str

    @property
    def skipped(self) -> bool:
        return self.code.lstrip().startswith(NOT_RUN)


def blocks(text: str) -> list[Block]:
    """The fenced code blocks of a Markdown text."""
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
    assert language is None, "README.md has an unclosed code block"
    return found


TEXT = README.read_text()
BLOCKS = blocks(TEXT)
PYTHON = [b for b in BLOCKS if b.language == "python"]
SHELL = [b for b in BLOCKS if b.language == "sh" and "limit-check" in b.code]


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


def check_values(record: list, code_lines: dict[int, str], block: Block) -> list[str]:
    problems = []
    for line, source, value in record:
        stated = NUMBER.findall(code_lines[line])
        actual = leaves(value)
        where = f"README.md:{block.line + line - 1}: {source!r}"
        if len(stated) != len(actual):
            problems.append(f"{where} states {stated}, computes {actual}")
        elif not all(matches(s, a) for s, a in zip(stated, actual)):
            problems.append(f"{where} states {stated}, computes {[float(f'{a:.6g}') for a in actual]}")
    return problems


def tables_holding(rows: list[str]) -> list[list[str]]:
    """The README tables (their data rows) that contain any of ``rows``."""
    lines = TEXT.splitlines()
    tables, current = [], []
    for line in lines + [""]:
        if line.startswith("|"):
            current.append(line)
        elif current:
            tables.append(current[2:])  # header and separator
            current = []
    return [t for t in tables if set(t) & set(rows)]


@pytest.mark.slow  # plans on lbr2
def test_python_snippets_run_as_written(tmp_path, monkeypatch, capsys, shell_runs):
    assert PYTHON, "README.md has no python block"
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    record: list = []

    def value(line, source, result):
        record.append((line, source, result))
        return result

    def printed(line, source, *args, **kwargs):
        record.append((line, source, args))
        print(*args, **kwargs)

    namespace = {"__name__": "__readme__", "__readme_value__": value, "__readme_print__": printed}
    problems, checked, skipped = [], 0, []
    for block in PYTHON:
        if block.skipped:
            reason = block.code.lstrip()[len(NOT_RUN):].splitlines()[0].strip()
            assert reason, f"README.md:{block.line}: '# not run:' needs a reason"
            skipped.append(block.line)
            continue
        record.clear()
        filename = f"README.md:{block.line}"
        tree = instrument(block.code, filename, record)
        # line numbers of the compiled block are README lines
        ast.increment_lineno(tree, block.line - 1)
        exec(compile(tree, "README.md", "exec"), namespace)
        output = capsys.readouterr().out
        comments = {line: text for line, text in stated_values(block.code).items()}
        problems += check_values(record, comments, block)
        checked += len(record)
        rows = [line for line in output.splitlines() if line.startswith("| ")]
        for row in rows:
            if row not in TEXT.splitlines():
                problems.append(f"README.md:{block.line}: prints the table row {row!r}, which the README lacks")
        for table in tables_holding(rows):
            extra = [row for row in table if row not in rows]
            if extra:
                problems.append(f"README.md:{block.line}: the README's table has rows the snippet does "
                                f"not print: {extra}")
    assert not problems, "\n".join(problems)
    assert checked >= 10  # the README states values; they are compared, not skipped
    assert len(skipped) <= 2, f"'# not run:' is for the rare snippet that cannot run here: {skipped}"


# ---------------------------------------------------------------------------------------
# sh blocks


def commands(block: Block) -> list[tuple[int, str]]:
    """(README line, command) of the command lines of an sh block."""
    out = []
    for offset, line in enumerate(block.code.splitlines()):
        if line.strip() and not line.lstrip().startswith("#"):
            out.append((block.line + offset, line.strip()))
    return out


def run_shell(directory: Path) -> list[tuple[int, str, subprocess.CompletedProcess]]:
    (directory / ".venv").symlink_to(Path(sys.prefix), target_is_directory=True)
    (directory / "examples").symlink_to(ROOT / "examples", target_is_directory=True)
    env = {**os.environ, "MPLBACKEND": "Agg"}
    results = []
    for block in SHELL:
        if block.skipped:
            continue
        for line, command in commands(block):
            results.append((line, command, subprocess.run(["bash", "-c", command], cwd=directory, env=env,
                                                          capture_output=True, text=True, timeout=300)))
    return results


@pytest.fixture(scope="module")
def shell_runs(tmp_path_factory):
    """The sh blocks' commands, run in a thread while the python blocks run (2 cores)."""
    directory = tmp_path_factory.mktemp("readme_sh")
    box: dict = {}

    def work():
        try:
            box["results"] = run_shell(directory)
        except BaseException as err:  # reported by the test that joins
            box["error"] = err

    thread = threading.Thread(target=work, daemon=True)
    thread.start()

    def join():
        thread.join()
        if "error" in box:
            raise box["error"]
        return box["results"], directory
    return join


@pytest.mark.slow  # command-line runs
def test_shell_commands_run_as_written(shell_runs):
    assert SHELL, "README.md has no sh block calling limit-check"
    for block in SHELL:
        for line, command in commands(block):
            if "limit-check" in command:
                assert command.startswith(COMMAND + " "), (
                    f"README.md:{line}: call the installed command as {COMMAND}: {command}")
    results, directory = shell_runs()
    assert results
    problems = []
    for line, command, done in results:
        where = f"README.md:{line}: {command}\n  exit {done.returncode}: {done.stderr.strip()[-400:]}"
        if done.returncode not in (0, 1) or "error:" in done.stderr:
            problems.append(where)
        elif done.returncode == 1 and not ("VIOLATED" in done.stdout or '"feasible": false' in done.stdout
                                           or "infeasible" in done.stderr):
            problems.append(where + " (exit 1 without a stated violation)")
    assert not problems, "\n".join(problems)
    # the files the commands name were written, where they were told to
    for _, command, _ in results:
        for option in ("--export", "--plot", "--html"):
            if f" {option} " in command:
                name = command.split(f" {option} ")[1].split()[0]
                assert (directory / name).stat().st_size > 0, (command, name)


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
    assert len(PYTHON) >= 8 and len(SHELL) >= 3  # the README's python and limit-check blocks are found
