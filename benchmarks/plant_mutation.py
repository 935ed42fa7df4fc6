"""Mutation score of ``SeaPlant``'s body: the code mutmut cannot reach.

mutmut skips decorated functions, and every method of ``SeaPlant`` is
defined inside the ``@TemplateSystem.define`` template ``SeaPlant_``. This
script is a small AST mutator for that code only: it parses
``seacd_drake/systems/plant.py``, enumerates the mutation sites inside
``SeaPlant_`` (binary ``+ - * /`` swapped, comparisons ``< <= > >= == !=``
moved to their neighbour, a unary minus removed, ``and``/``or`` swapped, a
number ``c`` made ``c + 1``, ``True``/``False`` swapped, a returned value
made ``None``; never inside docstrings, f-strings, ``raise`` statements or
warning calls), writes each mutant into a copy of the repository (``python
-m pytest`` from the copy imports the copy's package first; checked before
the run with one deliberately broken mutant) and runs a fast plant test
selection with ``-x``. A failing or timed-out run kills the mutant.

    python benchmarks/plant_mutation.py [--sample N] [--seed S] [--only K ...]
                                        [--sites] [--tests ARG ...]
                                        [--timeout-factor F] [--template NAME]

``--sample N`` runs N sites drawn with ``random.Random(seed)`` (default
seed 0); ``--only`` runs the given site numbers (as ``--sites`` lists
them); ``--tests`` replaces the test selection (pytest arguments). Prints
each mutant's status (a killed one with the first test that failed), then
killed / total and each survivor with its line and change.
One mutant at a time. Not part of CI: about 5-13 s a mutant.
"""

from __future__ import annotations

import argparse
import ast
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PLANT = Path("seacd_drake/systems/plant.py")
TEMPLATE = "SeaPlant_"
#: the other templates in plant.py (``--template``): the compiled plant's
#: NaN check and its Python outputs
TEMPLATES = ("SeaPlant_", "SeaPlantOutputs_", "DamperCommandCheck_")
#: the fast plant tests (the two slowest stick/slip runs left out)
TESTS = [
    "tests/test_plant_helpers.py",
    "tests/test_plant.py",
    "tests/test_plant_mutants.py",
    "tests/test_ideal_closed_form.py",
    "tests/test_stick_slip.py",
    "tests/test_compiled_plant.py",
    "-k",
    "not regularized_friction and not stick_intervals",
]
_SWAP_BIN = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult}
_SWAP_CMP = {
    ast.Lt: ast.LtE,
    ast.LtE: ast.Lt,
    ast.Gt: ast.GtE,
    ast.GtE: ast.Gt,
    ast.Eq: ast.NotEq,
    ast.NotEq: ast.Eq,
}
_SYMBOL = {
    ast.Add: "+",
    ast.Sub: "-",
    ast.Mult: "*",
    ast.Div: "/",
    ast.Lt: "<",
    ast.LtE: "<=",
    ast.Gt: ">",
    ast.GtE: ">=",
    ast.Eq: "==",
    ast.NotEq: "!=",
    ast.And: "and",
    ast.Or: "or",
}
_COPIED = ("seacd_drake", "controllers", "diagrams", "tests", "examples", "pyproject.toml")


@dataclass(frozen=True)
class Site:
    """One mutation: the node's line and what changes."""

    number: int
    line: int
    change: str


def _is_docstring(node: ast.AST) -> bool:
    return (
        isinstance(node, ast.Expr)
        and isinstance(node.value, ast.Constant)
        and isinstance(node.value.value, str)
    )


def _is_warning(node: ast.AST) -> bool:
    """A call of ``warnings.warn`` or a logger (its text is a message)."""
    if not isinstance(node, ast.Call):
        return False
    name = ast.unparse(node.func)
    return name.startswith(("warnings.", "log.", "logger.", "logging.")) or name == "warn"


def _nodes(node: ast.AST):
    """``node`` and its descendants, depth first, without messages and docs."""
    yield node
    for child in ast.iter_child_nodes(node):
        if _is_docstring(child) or _is_warning(child):
            continue
        if isinstance(child, (ast.JoinedStr, ast.Raise, ast.arg)):
            continue
        if isinstance(child, ast.expr) and child is getattr(node, "returns", None):
            continue
        if isinstance(node, ast.AnnAssign) and child is node.annotation:
            continue
        yield from _nodes(child)


def _mutations(node: ast.AST) -> list[tuple[str, object]]:
    """``[(change, apply)]`` for one node; ``apply(node)`` mutates in place."""
    out: list[tuple[str, object]] = []
    if isinstance(node, ast.BinOp) and type(node.op) in _SWAP_BIN:
        new = _SWAP_BIN[type(node.op)]
        out.append(
            (
                f"{_SYMBOL[type(node.op)]} -> {_SYMBOL[new]}",
                lambda n, new=new: setattr(n, "op", new()),
            )
        )
    elif isinstance(node, ast.Compare):
        for i, op in enumerate(node.ops):
            if type(op) in _SWAP_CMP:
                new = _SWAP_CMP[type(op)]

                def apply(n, i=i, new=new):
                    n.ops[i] = new()

                out.append((f"{_SYMBOL[type(op)]} -> {_SYMBOL[new]}", apply))
    elif isinstance(node, ast.BoolOp):
        new = ast.Or if isinstance(node.op, ast.And) else ast.And
        out.append(
            (
                f"{_SYMBOL[type(node.op)]} -> {_SYMBOL[new]}",
                lambda n, new=new: setattr(n, "op", new()),
            )
        )
    elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        out.append(("unary minus removed", lambda n: setattr(n, "op", ast.UAdd())))
    elif isinstance(node, ast.Constant) and isinstance(node.value, bool):
        out.append(
            (f"{node.value} -> {not node.value}", lambda n: setattr(n, "value", not n.value))
        )
    elif isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
        out.append(
            (f"{node.value!r} -> {node.value + 1!r}", lambda n: setattr(n, "value", n.value + 1))
        )
    elif isinstance(node, ast.Return) and node.value is not None:
        if not (isinstance(node.value, ast.Constant) and node.value.value is None):
            out.append(("return value -> None", lambda n: setattr(n, "value", ast.Constant(None))))
    return out


def _template(tree: ast.Module, name: str) -> ast.FunctionDef:
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and node.name == name:
            return node
    raise SystemExit(f"{PLANT}: no function {name}")


def _walk_sites(tree: ast.Module, name: str):
    """``(node, change, apply)`` for every site of template ``name``, in a fixed order."""
    template = _template(tree, name)
    for stmt in template.body:
        for node in _nodes(stmt):
            for change, apply in _mutations(node):
                yield node, change, apply


def sites(source: str, name: str = TEMPLATE) -> list[Site]:
    """Every mutation site of template ``name``'s body, numbered from 0."""
    tree = ast.parse(source)
    lines = source.splitlines()
    found = []
    for number, (node, change, _) in enumerate(_walk_sites(tree, name)):
        text = lines[node.lineno - 1].strip()
        found.append(Site(number, node.lineno, f"{change}   [{text[:70]}]"))
    return found


def mutant(source: str, number: int, name: str = TEMPLATE) -> str:
    """The source of plant.py with site ``number`` of template ``name`` mutated."""
    tree = ast.parse(source)
    for k, (node, _, apply) in enumerate(_walk_sites(tree, name)):
        if k == number:
            apply(node)
            return ast.unparse(ast.fix_missing_locations(tree)) + "\n"
    raise IndexError(number)


def _copy_repo(dest: Path) -> None:
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".hypothesis")
    for name in _COPIED:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dest / name, symlinks=True, ignore=ignore)
        elif src.exists():
            shutil.copy2(src, dest / name)


def _pytest(copy_root: Path, timeout: float | None, extra: list[str] | None = None):
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    env.pop("PYTHONPATH", None)
    cmd = [
        sys.executable,
        "-m",
        "pytest",
        "-x",
        "-q",
        "-p",
        "no:cacheprovider",
        "-p",
        "no:randomly",
    ]
    if extra is None:
        extra = [t for t in TESTS if not t.endswith(".py") or (copy_root / t).exists()]
    cmd += extra
    try:
        run = subprocess.run(
            cmd,
            cwd=copy_root,
            env=env,
            capture_output=True,
            text=True,
            timeout=timeout,
            check=False,
        )
    except subprocess.TimeoutExpired:
        return "timeout", ""
    return ("survived" if run.returncode == 0 else "killed"), run.stdout + run.stderr


def _first_failure(out: str) -> str:
    """`` by TEST``: the first failing test pytest's summary names."""
    for line in out.splitlines():
        if line.startswith(("FAILED ", "ERROR ")):
            return " by " + line.split()[1].split(" - ")[0]
    return ""


def _check_overlay(copy_root: Path, source: str) -> None:
    """The copy's package is the one imported, and a broken plant fails."""
    probe = subprocess.run(
        [sys.executable, "-c", "import seacd_drake.systems.plant as p; print(p.__file__)"],
        cwd=copy_root,
        env=dict(os.environ, PYTHONDONTWRITEBYTECODE="1"),
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    if not Path(probe).resolve().is_relative_to(copy_root.resolve()):
        raise SystemExit(f"the tests would import {probe}, not the mutated copy")
    broken = source.replace(
        "            LeafSystem_[T].__init__(self, converter=converter)\n",
        "            LeafSystem_[T].__init__(self, converter=converter)\n"
        "            raise RuntimeError('deliberately broken mutant')\n",
        1,
    )
    if broken == source:
        raise SystemExit("could not plant the deliberately broken mutant")
    (copy_root / PLANT).write_text(broken, "utf-8")
    status, out = _pytest(copy_root, None, ["tests/test_plant.py"])
    if status != "killed" or "deliberately broken mutant" not in out:
        raise SystemExit("a deliberately broken plant.py did not fail the tests")
    (copy_root / PLANT).write_text(source, "utf-8")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sample", type=int, help="run this many sites, drawn with --seed")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--only", type=int, nargs="+", help="run these site numbers")
    ap.add_argument("--sites", action="store_true", help="list the sites and stop")
    ap.add_argument("--tests", nargs="+", help="pytest arguments instead of the selection")
    ap.add_argument("--timeout-factor", type=float, default=4.0, help="x the clean run's time")
    ap.add_argument("--template", choices=TEMPLATES, default=TEMPLATE, help="the code to mutate")
    args = ap.parse_args(argv)
    source = (ROOT / PLANT).read_text("utf-8")
    every = sites(source, args.template)
    if args.sites:
        for s in every:
            print(f"{s.number:4d} line {s.line:4d}: {s.change}")
        print(f"{len(every)} sites")
        return 0
    chosen = every
    if args.only:
        chosen = [every[k] for k in args.only]
    elif args.sample is not None and args.sample < len(every):
        picks = sorted(random.Random(args.seed).sample(range(len(every)), args.sample))
        chosen = [every[k] for k in picks]
    with tempfile.TemporaryDirectory(prefix="plant-mutants-") as tmp:
        copy_root = Path(tmp)
        _copy_repo(copy_root)
        _check_overlay(copy_root, source)
        start = time.monotonic()
        status, out = _pytest(copy_root, None, args.tests)
        clean = time.monotonic() - start
        if status != "survived":
            print(out[-3000:], file=sys.stderr)
            raise SystemExit("the test selection fails on the unmutated plant")
        timeout = args.timeout_factor * clean + 5.0
        print(
            f"{len(every)} sites in {args.template}; running {len(chosen)}"
            + (f" (sample, seed {args.seed})" if args.sample and not args.only else "")
            + f"; clean run {clean:.1f} s, timeout {timeout:.0f} s",
            flush=True,
        )
        survivors: list[Site] = []
        killed = 0
        for s in chosen:
            (copy_root / PLANT).write_text(mutant(source, s.number, args.template), "utf-8")
            status, out = _pytest(copy_root, timeout, args.tests)
            if status == "survived":
                survivors.append(s)
            else:
                killed += 1
            by = _first_failure(out) if status == "killed" else ""
            print(f"  {s.number:4d} {status:8s} line {s.line}: {s.change}{by}", flush=True)
        total = len(chosen)
        print(f"killed {killed} / {total} ({killed / max(total, 1):.1%})")
        for s in survivors:
            print(f"  survived #{s.number} line {s.line}: {s.change}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
