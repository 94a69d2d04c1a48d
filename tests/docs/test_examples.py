"""Every shell and Python example of README.md and docs/*.md runs, or says why it does not.

A fenced ```sh / ```bash / ```python block runs as it is written, unless the line before it
(blank lines aside) is one of these HTML comments, which the rendered page does not show:

    <!-- not run: REASON -->                        never run (REASON is required)
    <!-- run with: "OLD" => "NEW", "A" => "B" -->    run with each OLD replaced by NEW (a tiny
                                                     budget); every OLD must be in the block
    <!-- needs python: MODULE -->                    skipped, with the pip command, when Python
                                                     cannot import MODULE (never in CI, where
                                                     SARAD_PYTHON_DEPS_REQUIRED=1)

Markers stack: several comment lines may stand before one block.

The blocks of one page run in order, in one scratch directory per page, where `build`,
`configs`, `tests`, `examples`, `tools`, `bench`, `docs` and `python` link to the build and the
checkout; so `build/sarad ...` and `configs/dqn.toml` mean what they mean in the checkout, and
what an example writes stays in the scratch directory. Shell blocks run under
`bash -euo pipefail`, Python blocks under this interpreter with the package on PYTHONPATH.

Run by ctest as docs.examples (SARAD_BINARY: the sarad binary; SARAD_PYTHON_DIR: the package's
build directory). Prints how many blocks ran and how many are marked not run.
"""

from __future__ import annotations

import concurrent.futures
import os
import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
LANGS = {"sh": "sh", "bash": "sh", "shell": "sh", "console": "sh", "python": "python", "py": "python"}
LINKED = ["configs", "tests", "examples", "tools", "bench", "docs", "python"]
FENCE = re.compile(r"^(\s*)```\s*([\w+-]*)\s*$")
NOT_RUN = re.compile(r"^<!--\s*not run:\s*(\S.*?)\s*-->$")
RUN_WITH = re.compile(r"^<!--\s*run with:\s*(.*?)\s*-->$")
NEEDS = re.compile(r"^<!--\s*needs python:\s*([\w.]+)\s*-->$")
PAIR = re.compile(r'"([^"]*)"\s*=>\s*"([^"]*)"')
BLOCK_TIMEOUT_S = 120


@dataclass
class Block:
    page: str
    line: int
    lang: str
    code: str
    not_run: str | None
    replacements: list[tuple[str, str]]
    needs: list[str]

    @property
    def name(self) -> str:
        return f"{self.page}:{self.line}"


def pages() -> list[Path]:
    found = [ROOT / "README.md"] + sorted((ROOT / "docs").rglob("*.md"))
    # The experiment reports under docs/results are written by `sarad experiment`, the scenario
    # specs under docs/spec quote highway-env's rules, the CLI reference is --help text: none
    # of them holds examples to run.
    skipped = {"results", "spec"}
    return [p for p in found
            if not skipped & set(p.relative_to(ROOT).parts[1:2]) and p.relative_to(ROOT) != Path("docs/reference/cli.md")]


def blocks_of(path: Path) -> list[Block]:
    lines = path.read_text().split("\n")
    rel = str(path.relative_to(ROOT))
    out: list[Block] = []
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        indent, lang = m.group(1), m.group(2).lower()
        j = i + 1
        while j < len(lines) and lines[j].strip() != "```":
            j += 1
        if lang in LANGS:
            code = "\n".join(line[len(indent):] if line.startswith(indent) else line for line in lines[i + 1:j])
            markers, k = [], i - 1
            while k >= 0 and (not lines[k].strip() or lines[k].strip().startswith("<!--")):
                if lines[k].strip():
                    markers.append(lines[k].strip())
                k -= 1
            not_run = next((m.group(1) for m in map(NOT_RUN.match, markers) if m), None)
            pairs = [p for m in map(RUN_WITH.match, markers) if m for p in PAIR.findall(m.group(1))]
            needs = [m.group(1) for m in map(NEEDS.match, markers) if m]
            out.append(Block(rel, i + 1, LANGS[lang], code, not_run, pairs, needs))
        i = j + 1
    return out


ALL = [b for p in pages() for b in blocks_of(p)]
BY_PAGE: dict[str, list[Block]] = {}
for _b in ALL:
    BY_PAGE.setdefault(_b.page, []).append(_b)


def test_every_page_has_been_read():
    assert ALL, "no fenced sh or python block found"
    print(f"\ndocs examples: {len(ALL)} blocks in {len(BY_PAGE)} pages: "
          f"{sum(b.not_run is None for b in ALL)} run, {sum(b.not_run is not None for b in ALL)} marked not run")


def test_markers_are_well_formed():
    for path in pages():
        for n, line in enumerate(path.read_text().split("\n"), 1):
            s = line.strip()
            if s.startswith("<!-- run with:"):
                m = RUN_WITH.match(s)
                assert m and PAIR.findall(m.group(1)), f"{path.name}:{n}: a run-with marker needs \"OLD\" => \"NEW\" pairs"
            if s.startswith("<!-- not run"):
                assert NOT_RUN.match(s), f"{path.name}:{n}: a not-run marker needs its reason: <!-- not run: REASON -->"


@pytest.fixture(scope="module")
def build_dir() -> Path:
    binary = os.environ.get("SARAD_BINARY", str(ROOT / "build" / "sarad"))
    if not os.access(binary, os.X_OK):
        pytest.fail(f"{binary}: no sarad binary (SARAD_BINARY)")
    return Path(binary).resolve().parent


def python_path(build: Path) -> str:
    parts = [os.environ.get("SARAD_PYTHON_DIR", str(build / "python"))]
    third_party = ROOT.parent / "shared" / "third_party" / "python"
    if third_party.is_dir():
        parts.append(str(third_party))
    if os.environ.get("PYTHONPATH"):
        parts.append(os.environ["PYTHONPATH"])
    return os.pathsep.join(parts)


def module_available(module: str) -> bool:
    build = Path(os.environ.get("SARAD_BINARY", str(ROOT / "build" / "sarad"))).resolve().parent
    done = subprocess.run([sys.executable, "-c", f"import {module}"], capture_output=True,
                          env={**os.environ, "PYTHONPATH": python_path(build)})
    return done.returncode == 0


def run_block(block: Block, work: Path, build: Path) -> None:
    code = block.code
    for old, new in block.replacements:
        assert old in code, f"{block.name}: the run-with marker replaces {old!r}, which the block does not hold"
        code = code.replace(old, new)
    env = dict(os.environ)
    env.update(PYTHONPATH=python_path(build), PYTHONDONTWRITEBYTECODE="1",
               SDL_VIDEODRIVER="dummy", SDL_AUDIODRIVER="dummy")
    if block.lang == "sh":
        command = ["bash", "-euo", "pipefail", "-c", code]
    else:
        command = [sys.executable, "-c", code]
    done = subprocess.run(command, cwd=work, env=env, capture_output=True, text=True, timeout=BLOCK_TIMEOUT_S)
    assert done.returncode == 0, (f"{block.name} ({block.lang}) exited with {done.returncode}\n--- code\n{code}\n"
                                  f"--- stdout\n{done.stdout[-3000:]}\n--- stderr\n{done.stderr[-3000:]}")


def run_page(page: str, build_dir: Path) -> tuple[str, str]:
    """("passed" | "skipped" | "failed", why) of one page's examples, in order."""
    runnable = [b for b in BY_PAGE[page] if b.not_run is None]
    if not runnable:
        return "skipped", f"{page}: every example is marked not run"
    with tempfile.TemporaryDirectory(prefix="sarad-docs-") as tmp:
        work = Path(tmp)
        (work / "build").symlink_to(build_dir)
        for name in LINKED:
            (work / name).symlink_to(ROOT / name)
        for block in runnable:
            for module in block.needs:
                if not module_available(module):
                    if os.environ.get("SARAD_PYTHON_DEPS_REQUIRED") == "1":
                        return "failed", f"{block.name} needs {module}, which this Python cannot import"
                    return "skipped", f"{block.name} needs {module}: pip install {module.replace('_', '-')}"
            try:
                run_block(block, work, build_dir)
            except AssertionError as e:
                return "failed", str(e)
    return "passed", ""


@pytest.fixture(scope="module")
def outcomes(request, build_dir: Path) -> dict[str, tuple[str, str]]:
    """The selected pages' outcomes; the pages run side by side on the CPUs (each page's blocks
    in order)."""
    selected = sorted({item.callspec.params["page"] for item in request.session.items
                       if item.originalname == "test_examples_of_page_run"})
    workers = max(1, min(2, len(os.sched_getaffinity(0))))
    with concurrent.futures.ThreadPoolExecutor(max_workers=workers) as pool:
        futures = {page: pool.submit(run_page, page, build_dir) for page in selected}
        return {page: f.result() for page, f in futures.items()}


@pytest.mark.parametrize("page", sorted(BY_PAGE))
def test_examples_of_page_run(page: str, outcomes: dict[str, tuple[str, str]]):
    status, why = outcomes[page]
    if status == "skipped":
        pytest.skip(why)
    if status != "passed":
        pytest.fail(why, pytrace=False)
