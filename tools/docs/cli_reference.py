#!/usr/bin/python3
"""Writes docs/reference/cli.md from the --help of every sarad command, or checks it.

    /usr/bin/python3 tools/docs/cli_reference.py --sarad build/sarad            # write the page
    /usr/bin/python3 tools/docs/cli_reference.py --sarad build/sarad --check    # exit 1 when it differs

The commands are found from the binary itself: `sarad --help` lists the commands, each
command's --help its subcommands, down to the leaves. The binary runs as "sarad" (argv[0]),
so the page does not depend on where the build is.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import difflib
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HEADER = """# CLI reference

Every `sarad` command's `--help`, generated from the binary by `tools/docs/cli_reference.py`
(`make docs` rewrites this page; the ctest `docs.cli_reference` fails when it and the binary
disagree). Exit status of every command: 0 done, 2 bad input (a one-line error naming the file,
key or value), 1 a failure of the machine (disk, database, a command), 130 interrupted.

"""


def help_text(sarad: str, path: list[str]) -> str:
    done = subprocess.run(["sarad", *path, "--help"], executable=sarad, capture_output=True, text=True,
                          timeout=60, env={**os.environ, "COLUMNS": "100"})
    if done.returncode != 0:
        sys.exit(f"cli_reference: 'sarad {' '.join(path)} --help' exited with {done.returncode}: {done.stderr.strip()}")
    return "\n".join(line.rstrip() for line in done.stdout.strip("\n").split("\n"))


def subcommands(text: str) -> list[str]:
    """The names listed under CLI11's "Subcommands:" heading."""
    names, inside = [], False
    for line in text.split("\n"):
        if re.match(r"^(Subcommands|SUBCOMMANDS):\s*$", line):
            inside = True
            continue
        if inside:
            m = re.match(r"^  (\S+)", line)
            if m:
                names.append(m.group(1))
            elif line.strip() and not line.startswith("   "):
                inside = False
    return names


def walk(sarad: str) -> list[tuple[list[str], str]]:
    """(path, --help text) of every command, depth first in the order --help lists them.

    The commands of one level ask at once (every learning command loads LibTorch first).
    """
    texts: dict[tuple[str, ...], str] = {}
    level: list[list[str]] = [[]]
    with concurrent.futures.ThreadPoolExecutor(max_workers=8) as pool:
        while level:
            for path, text in zip(level, pool.map(lambda p: help_text(sarad, p), level)):
                texts[tuple(path)] = text
            level = [[*path, name] for path in level for name in subcommands(texts[tuple(path)])]
    out: list[tuple[list[str], str]] = []

    def visit(path: list[str]) -> None:
        out.append((path, texts[tuple(path)]))
        for name in subcommands(texts[tuple(path)]):
            visit([*path, name])

    visit([])
    return out


def page(sarad: str) -> str:
    entries = walk(sarad)
    parts = [HEADER]
    commands = [p for p, _ in entries if p]
    parts.append("Commands: " + ", ".join(f"[`sarad {' '.join(p)}`](#{anchor(p)})" for p in commands) + ".\n\n")
    for path, text in entries:
        title = " ".join(["sarad", *path])
        parts.append(f"## `{title}`\n\n```text\n{text}\n```\n\n")
    return "".join(parts).rstrip("\n") + "\n"


def anchor(path: list[str]) -> str:
    """MkDocs' (Python-Markdown toc) slug of the heading `sarad ...`."""
    return "-".join(["sarad", *path])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sarad", default=str(ROOT / "build" / "sarad"), help="the sarad binary")
    parser.add_argument("--out", default=str(ROOT / "docs" / "reference" / "cli.md"), help="the page")
    parser.add_argument("--check", action="store_true", help="compare with the page instead of writing it")
    args = parser.parse_args()
    if not os.access(args.sarad, os.X_OK):
        sys.exit(f"cli_reference: {args.sarad}: no sarad binary there (build it first)")
    text = page(args.sarad)
    out = Path(args.out)
    if args.check:
        old = out.read_text() if out.exists() else ""
        if old == text:
            print(f"cli_reference: {out} agrees with {args.sarad} --help")
            return 0
        sys.stdout.writelines(difflib.unified_diff(old.splitlines(True), text.splitlines(True),
                                                   str(out), "sarad --help"))
        print(f"cli_reference: {out} differs from the binary's --help; run "
              f"/usr/bin/python3 tools/docs/cli_reference.py (or make docs) to rewrite it")
        return 1
    tmp = out.with_suffix(".md.tmp")
    tmp.write_text(text)
    tmp.replace(out)
    print(f"cli_reference: wrote {out} ({len(text.splitlines())} lines)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
