"""The docs site builds with `mkdocs build --strict`, and its own links hold.

MkDocs 1.4 checks links to pages but not their anchors, images or other files; this test builds
the site into a scratch directory and checks every relative href and src of every page outside
docs/results (the experiment reports link to run directories that stay out of the repository):
the file exists, and an anchor names an id on the page. Run by ctest as docs.site.
"""

from __future__ import annotations

import html.parser
import subprocess
import sys
import tempfile
from pathlib import Path
from urllib.parse import unquote, urlsplit

ROOT = Path(__file__).resolve().parents[2]


class Links(html.parser.HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.ids: set[str] = set()
        self.links: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if a.get("id"):
            self.ids.add(a["id"])
        for key in ("href", "src"):
            if a.get(key):
                self.links.append(a[key])


def parse(path: Path) -> Links:
    p = Links()
    p.feed(path.read_text(errors="replace"))
    return p


def test_the_site_builds_strict_and_its_links_hold():
    with tempfile.TemporaryDirectory(prefix="sarad-site-") as tmp:
        site = Path(tmp) / "site"
        done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(ROOT / "mkdocs.yml"),
                               "-d", str(site)], capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, f"mkdocs build --strict failed:\n{done.stdout}\n{done.stderr}"
        pages = {p: parse(p) for p in site.rglob("*.html")
                 if "results" not in p.relative_to(site).parts[:1] and p.name != "404.html"}
        assert (site / "index.html") in pages
        broken = []
        for page, links in pages.items():
            for link in links.links:
                parts = urlsplit(link)
                if parts.scheme or link.startswith("//") or link.startswith("data:"):
                    continue
                target = page if not parts.path else (page.parent / unquote(parts.path)).resolve()
                if parts.path.endswith("/"):
                    target = target / "index.html"
                if not target.exists():
                    broken.append(f"{page.relative_to(site)}: {link} (no such file)")
                    continue
                if parts.fragment and target.suffix == ".html":
                    ids = pages[target].ids if target in pages else parse(target).ids
                    if unquote(parts.fragment) not in ids:
                        broken.append(f"{page.relative_to(site)}: {link} (no such anchor)")
        assert not broken, "broken links:\n" + "\n".join(sorted(set(broken)))
