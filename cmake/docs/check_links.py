"""Checks the relative links of Markdown files: each leads to a file that exists and each #anchor
to a heading of the Markdown file it names. No network: links with a scheme are not fetched.

    check_links.py [--inside DIR] FILE.md...

--inside DIR: links from files under DIR must stay under DIR (the site holds nothing else).
Prints one line per broken link and exits 1 if there is any. Anchors are the ids Python-Markdown's
toc extension gives headings (what mkdocs uses; the same as GitHub's for plain headings).
"""

import os
import re
import sys
import unicodedata
from urllib.parse import unquote, urlsplit

FENCE = re.compile(r"^\s{0,3}(```|~~~)")
CODE_SPAN = re.compile(r"(`+)(?:(?!\1).)+?\1")
# [text](url "title") and ![alt](url); text may hold one level of brackets
LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]\(\s*<?([^\s)>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
REF_DEF = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s+.*)?$")
HEADING = re.compile(r"^\s{0,3}(#{1,6})\s+(.*?)\s*#*\s*$")


def prose_lines(path):
    """(line number, text) of the lines outside fenced code, with code spans blanked."""
    with open(path, encoding="utf-8") as f:
        lines = f.read().splitlines()
    fence = None
    for n, line in enumerate(lines, 1):
        m = FENCE.match(line)
        if fence:
            if m and m.group(1) == fence:
                fence = None
            continue
        if m:
            fence = m.group(1)
            continue
        yield n, CODE_SPAN.sub(lambda c: " " * len(c.group(0)), line)


def slugify(text):
    # markdown.extensions.toc.slugify, after the inline markup is gone
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", text)
    text = text.replace("`", "").replace("**", "").replace("*", "")
    text = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode("ascii")
    text = re.sub(r"[^\w\s-]", "", text).strip().lower()
    return re.sub(r"[-\s]+", "-", text)


_anchors = {}


def anchors(path):
    if path not in _anchors:
        ids = set()
        with open(path, encoding="utf-8") as f:
            raw = f.read().splitlines()
        fence = None
        for line in raw:
            m = FENCE.match(line)
            if fence:
                fence = None if m and m.group(1) == fence else fence
                continue
            if m:
                fence = m.group(1)
                continue
            h = HEADING.match(line)
            if h:
                base = slug = slugify(h.group(2))
                k = 0
                while slug in ids or not slug:  # toc's unique(): _1, _2, ...
                    k += 1
                    slug = f"{base}_{k}"
                ids.add(slug)
        _anchors[path] = ids
    return _anchors[path]


def check(path, inside):
    bad = []
    here = os.path.dirname(path)
    for n, line in prose_lines(path):
        urls = [m.group(1) for m in LINK.finditer(line)]
        ref = REF_DEF.match(line)
        if ref:
            urls.append(ref.group(1))
        for url in urls:
            parts = urlsplit(url)
            if parts.scheme or parts.netloc:
                continue  # external: not fetched
            where = f"{path}:{n}: {url}"
            if url.startswith("/"):
                bad.append(f"{where}: an absolute path, which neither the site nor a checkout resolves")
                continue
            target = os.path.normpath(os.path.join(here, unquote(parts.path))) if parts.path else path
            if not os.path.exists(target):
                bad.append(f"{where}: no such file ({target})")
                continue
            if inside and is_under(path, inside) and not is_under(target, inside):
                bad.append(f"{where}: leads out of {inside}, which the site does not hold")
                continue
            if parts.fragment and target.endswith(".md") and os.path.isfile(target):
                if unquote(parts.fragment) not in anchors(target):
                    bad.append(f"{where}: no heading #{parts.fragment} in {target}")
    return bad


def is_under(path, folder):
    path, folder = os.path.realpath(path), os.path.realpath(folder)
    return path == folder or path.startswith(folder + os.sep)


def main(argv):
    inside = None
    if len(argv) > 1 and argv[0] == "--inside":
        inside, argv = argv[1], argv[2:]
    if not argv:
        sys.exit("usage: check_links.py [--inside DIR] FILE.md...")
    bad = []
    for path in argv:
        bad += check(path, inside)
    for b in bad:
        print(f"broken link: {b}")
    print(f"check_links: {len(argv)} files, {len(bad)} broken links")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
