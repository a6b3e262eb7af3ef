"""The docs' links: every relative link of README.md and docs/ names a file that exists and,
with a #fragment, a heading of that file (GitHub's anchors)."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
LINK = re.compile(r"\]\(([^)\s]+)\)")


def anchors(path: Path) -> set:
    """GitHub's anchors of a page's headings: lower case, punctuation but - and _ dropped,
    each space a -; a repeated heading gets -1, -2, ..."""
    out, seen = set(), {}
    fence = False
    for line in path.read_text().splitlines():
        if line.startswith("```"):
            fence = not fence
        if fence or not line.startswith("#"):
            continue
        text = line.lstrip("#").strip().lower()
        slug = re.sub(r"[^\w\- ]", "", text).replace(" ", "-")
        n = seen.get(slug, 0)
        out.add(slug if n == 0 else f"{slug}-{n}")
        seen[slug] = n + 1
    return out


def broken_links() -> list:
    bad = []
    for page in PAGES:
        text = re.sub(r"```.*?```", "", page.read_text(), flags=re.S)
        for target in LINK.findall(text):
            if re.match(r"[a-z]+:", target):
                continue
            name, _, frag = target.partition("#")
            dest = (page.parent / name).resolve() if name else page
            if not dest.exists():
                bad.append(f"{page.relative_to(ROOT)}: {target} (no such file)")
            elif frag and dest.suffix == ".md" and frag not in anchors(dest):
                bad.append(f"{page.relative_to(ROOT)}: {target} (no such heading)")
    return bad


def test_the_anchor_rule_on_headings_with_punctuation(tmp_path):
    p = tmp_path / "a.md"
    p.write_text("# B, theta_i = 30, with rounded corners\n## Repeat\n## Repeat\n```\n# not a heading\n```\n")
    assert anchors(p) == {"b-theta_i--30-with-rounded-corners", "repeat", "repeat-1"}


def test_every_relative_link_of_the_docs_resolves():
    bad = broken_links()
    assert not bad, "\n".join(bad)
