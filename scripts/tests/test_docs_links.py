"""The README and the docs pages link only to what exists (ctest docs_links_py).

Every relative link and image of README.md and docs/*.md (outside code blocks and inline code)
must name a file or folder of the repository, and an anchor (`page.md#section`, `#section`) must
be a heading of that page as GitHub slugs it; a `docs/NAME.md` named in the text must exist too.
Absolute URLs are not fetched. The checker's own tests show that it catches a missing file, a
missing anchor and a link out of the repository.
"""
import glob
import os
import re
import unicodedata

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# [text](target) and ![alt](target); the target up to the first space or ")" (an optional
# "title" after it is allowed)
LINK = re.compile(r"!?\[((?:[^\[\]]|\[[^\[\]]*\])*)\]\(\s*<?([^)\s>]*)>?(?:\s+\"[^\"]*\")?\s*\)")
DOC_MENTION = re.compile(r"(?<![\w./-])docs/[\w.-]+\.md\b")
FENCE = re.compile(r"^\s*(```|~~~)")
HEADING = re.compile(r"^ {0,3}(#{1,6})\s+(.*?)\s*#*\s*$")
EXTERNAL = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*:")


def prose_lines(text):
    """(markdown text) => [(line number, line)] outside fenced code blocks, inline code blanked."""
    out, fence = [], None
    for n, line in enumerate(text.split("\n"), 1):
        m = FENCE.match(line)
        if m:
            if fence is None:
                fence = m.group(1)
            elif m.group(1) == fence:
                fence = None
            continue
        if fence is None:
            out.append((n, re.sub(r"`[^`]*`", lambda c: " " * len(c.group(0)), line)))
    return out


def slug(heading):
    """(heading text) => GitHub's anchor: lower case, markup and punctuation dropped, spaces ->
    hyphens (letters, digits, marks, "_" and "-" stay)."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link's text
    out = []
    for c in text.lower():
        cat = unicodedata.category(c)
        if c in "_-" or cat[0] in "LNM":
            out.append(c)
        elif c == " ":
            out.append("-")
    return "".join(out)


def anchors(text):
    """(markdown text) => the set of anchors its headings get (duplicates numbered -1, -2, ...)."""
    seen, result = {}, set()
    fence = None
    for line in text.split("\n"):
        m = FENCE.match(line)
        if m:
            fence = m.group(1) if fence is None else (None if m.group(1) == fence else fence)
            continue
        if fence is not None:
            continue
        h = HEADING.match(line)
        if not h:
            continue
        s = slug(h.group(2))
        n = seen.get(s, 0)
        seen[s] = n + 1
        result.add(s if n == 0 else "%s-%d" % (s, n))
    return result


def check_page(path, root):
    """(markdown file, repository root) => ["FILE:LINE: what is wrong", ...]"""
    with open(path, encoding="utf-8") as f:
        text = f.read()
    rel = os.path.relpath(path, root)
    problems = []
    cache = {}

    def page_anchors(p):
        if p not in cache:
            with open(p, encoding="utf-8") as f:
                cache[p] = anchors(f.read())
        return cache[p]

    for n, line in prose_lines(text):
        for m in LINK.finditer(line):
            target = m.group(2)
            if not target or EXTERNAL.match(target):
                continue
            file_part, _, anchor = target.partition("#")
            dest = (os.path.normpath(os.path.join(os.path.dirname(path), file_part))
                    if file_part else path)
            where = "%s:%d: link %s" % (rel, n, target)
            if os.path.relpath(dest, root).startswith(".."):
                problems.append("%s: leaves the repository" % where)
                continue
            if not os.path.exists(dest):
                problems.append("%s: %s does not exist" % (where, os.path.relpath(dest, root)))
                continue
            if anchor:
                if not dest.endswith(".md") or os.path.isdir(dest):
                    problems.append("%s: an anchor on a file that is no markdown page" % where)
                elif anchor not in page_anchors(dest):
                    problems.append("%s: %s has no heading with the anchor #%s"
                                    % (where, os.path.relpath(dest, root), anchor))
        for m in DOC_MENTION.finditer(LINK.sub(lambda k: k.group(1), line)):
            if not os.path.isfile(os.path.join(root, m.group(0))):
                problems.append("%s:%d: names %s, which does not exist" % (rel, n, m.group(0)))
    return problems


def pages(root):
    return [os.path.join(root, "README.md")] + sorted(glob.glob(os.path.join(root, "docs", "*.md")))


def test_every_relative_link_and_anchor_resolves():
    assert os.path.isfile(os.path.join(ROOT, "README.md")), "README.md missing: a broken checkout"
    problems = []
    for p in pages(ROOT):
        problems += check_page(p, ROOT)
    assert not problems, "broken links:\n" + "\n".join(problems)


@pytest.mark.parametrize("heading, expected", [
    ("Pool over many servers", "pool-over-many-servers"),
    ("An agent for reach: `scripts/agents/ppo_reach.py`", "an-agent-for-reach-scriptsagentsppo_reachpy"),
    ("Paper gains vs Ziegler–Nichols vs refined", "paper-gains-vs-zieglernichols-vs-refined"),
    ("LCM protocol, `armenv serve`, `armenv agent` and the Python client",
     "lcm-protocol-armenv-serve-armenv-agent-and-the-python-client"),
    ("Off-policy learners with HER: `sac_her.py`", "off-policy-learners-with-her-sac_herpy"),
])
def test_slugs_are_githubs(heading, expected):
    assert slug(heading) == expected


def test_the_checker_catches_broken_links(tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "a.md").write_text("# A page\n\n## Some section\n\n## Some section\n",
                                            encoding="utf-8")
    (tmp_path / "README.md").write_text(
        "# Top\n\n"
        "[fine](docs/a.md#some-section) [fine too](docs/a.md#some-section-1) [self](#top)\n"
        "[gone](docs/b.md) [no anchor](docs/a.md#nowhere) [no self anchor](#bottom)\n"
        "[out](../elsewhere/x.md) ![picture](docs/missing.png) named: docs/c.md\n"
        "`[in code](docs/b.md)` and https://example.org/x are not checked\n"
        "```\n[in a block](docs/b.md)\n```\n", encoding="utf-8")
    problems = check_page(str(tmp_path / "README.md"), str(tmp_path))
    assert len(problems) == 6, problems
    for what in ("docs/b.md does not exist", "no heading with the anchor #nowhere",
                 "no heading with the anchor #bottom", "leaves the repository",
                 "docs/missing.png does not exist", "names docs/c.md"):
        assert any(what in p for p in problems), (what, problems)
    assert all(p.startswith("README.md:") for p in problems), problems
