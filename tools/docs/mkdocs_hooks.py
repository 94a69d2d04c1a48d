"""MkDocs hooks of the docs site (mkdocs.yml: hooks).

- The scenario specs (docs/spec/*.md) join the nav by themselves, titled by their first heading,
  so a new spec needs no edit of mkdocs.yml.
- mkdocstrings turns on mkdocs-autorefs, which reads any `[a][b]` outside code as a
  cross-reference and warns when it names no documented object; with --strict that fails the
  build. The site uses no such cross-references, and the specs' formulas (`route[0][:2]`) are
  written that way: their text is kept as written, so these warnings are dropped.
"""

import logging
from pathlib import Path


def _title(path: Path) -> str:
    """A spec's nav title: its first heading without the "highway-env 1.12.1" prefix and the ids
    after the scenario's name ("# highway-env 1.12.1 merge: `merge-v0`, ..." is "Merge")."""
    for line in path.read_text().split("\n"):
        if line.startswith("# "):
            title = line[2:].replace("`", "").strip()
            title = title.removeprefix("highway-env 1.12.1").strip(" :")
            title = title.split(": ")[0].strip() or title
            return title[:1].upper() + title[1:]
    return path.stem


def on_config(config, **kwargs):
    logging.getLogger("mkdocs.plugins.mkdocs_autorefs.plugin").setLevel(logging.ERROR)
    docs = Path(config["docs_dir"])
    specs = sorted((docs / "spec").glob("*.md"), key=lambda p: (p.name != "index.md", p.name))
    nav = config["nav"]
    if specs and nav is not None and not any("Scenario specs" in entry for entry in nav if isinstance(entry, dict)):
        section = [{_title(p): f"spec/{p.name}"} for p in specs]
        at = next((i for i, e in enumerate(nav) if isinstance(e, dict) and "Design and architecture" in e), len(nav))
        nav.insert(at, {"Scenario specs": section})
    return config
