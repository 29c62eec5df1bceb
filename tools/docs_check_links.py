#!/usr/bin/env python3
"""Check every internal link, anchor and image of a built documentation site.

mkdocs --strict refuses a link to a missing page; this also refuses a link to a missing
anchor (page.html#no-such-heading, or #no-such-heading on the same page) and an image that
is not in the site. With --markdown FILE (the repository's README.md, which is not a page of
the site), the relative links of FILE are checked too: the file must exist, and an anchor into
a page of the site (docs/PAGE.md#anchor) must exist in the built page. Exit status 0 when every
target exists, 1 otherwise (each broken link is printed as SOURCE: TARGET: reason), 2 for a bad
command line.

    tools/docs_check_links.py build/docs-site --markdown README.md --docs-dir docs
"""
import argparse
import html.parser
import os
import re
import sys
import urllib.parse


class _PageParser(html.parser.HTMLParser):
    """Collects the ids a page defines and the internal links and images it uses."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.ids = set()
        self.links = []  # (attribute, value)

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        for key in ("id", "name"):
            if attrs.get(key):
                self.ids.add(attrs[key])
        if tag == "a" and attrs.get("href"):
            self.links.append(("href", attrs["href"]))
        if tag == "img" and attrs.get("src"):
            self.links.append(("src", attrs["src"]))


def _is_external(url):
    parsed = urllib.parse.urlparse(url)
    return bool(parsed.scheme) or url.startswith("//")


def check_markdown(markdown, docs_dir, site, pages):
    """Broken relative links of a Markdown file outside the site: [(source, url, reason)]."""
    broken = []
    with open(markdown, encoding="utf-8") as f:
        text = f.read()
    text = re.sub(r"```.*?```", "", text, flags=re.S)  # no links inside code blocks
    for url in re.findall(r"\]\(([^)\s]+)\)", text):
        if _is_external(url) or url.startswith("mailto:"):
            continue
        target, _, fragment = url.partition("#")
        path = os.path.normpath(os.path.join(os.path.dirname(markdown), target)) if target \
            else markdown
        if not os.path.exists(path):
            broken.append((markdown, url, "no such file"))
            continue
        inside = os.path.relpath(path, docs_dir)
        if fragment and path.endswith(".md") and not inside.startswith(".."):
            name = "index.html" if inside == "README.md" else inside[:-3] + ".html"
            page = pages.get(os.path.normpath(os.path.join(site, name)))
            if page is None or fragment not in page.ids:
                broken.append((markdown, url, "no such anchor"))
    return broken


def main():
    parser = argparse.ArgumentParser(
        description="Check the internal links, anchors and images of a built site "
        "(exit 1 on any broken one).")
    parser.add_argument("site", help="the built site's directory (mkdocs build -d DIR)")
    parser.add_argument("--markdown", action="append", default=[],
                        help="also check the relative links of this Markdown file (repeatable)")
    parser.add_argument("--docs-dir", default="docs",
                        help="the site's source directory, for --markdown's anchors (default: docs)")
    args = parser.parse_args()
    if not os.path.isdir(args.site):
        print(f"docs_check_links.py: {args.site}: not a directory", file=sys.stderr)
        return 2

    pages = {}
    for root, dirs, files in os.walk(args.site):
        dirs[:] = [d for d in dirs if d not in ("assets", "search")]
        for name in files:
            if name.endswith(".html"):
                path = os.path.normpath(os.path.join(root, name))
                page = _PageParser()
                with open(path, encoding="utf-8") as f:
                    page.feed(f.read())
                pages[path] = page

    broken = []
    for path, page in sorted(pages.items()):
        for attribute, url in page.links:
            if _is_external(url) or url.startswith("mailto:"):
                continue
            target, _, fragment = url.partition("#")
            target = urllib.parse.unquote(target)
            fragment = urllib.parse.unquote(fragment)
            if target.startswith("/"):  # from the site's root (the 404 page's links)
                resolved = os.path.normpath(os.path.join(args.site, target.lstrip("/")))
            elif target:
                resolved = os.path.normpath(os.path.join(os.path.dirname(path), target))
            else:
                resolved = path
            if os.path.isdir(resolved):
                resolved = os.path.join(resolved, "index.html")
            if not os.path.exists(resolved):
                broken.append((path, url, "no such file"))
                continue
            if fragment and attribute == "href":
                if resolved not in pages:
                    continue  # an anchor into a non-HTML file is not checked
                if fragment not in pages[resolved].ids:
                    broken.append((path, url, "no such anchor"))
    for path, url, reason in broken:
        print(f"{os.path.relpath(path, args.site)}: {url}: {reason}", file=sys.stderr)
    for markdown in args.markdown:
        for source, url, reason in check_markdown(markdown, args.docs_dir, args.site, pages):
            print(f"{source}: {url}: {reason}", file=sys.stderr)
            broken.append((source, url, reason))
    checked = sum(len(p.links) for p in pages.values())
    print(f"docs_check_links.py: {len(pages)} pages, {checked} links and images, "
          f"{len(broken)} broken")
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
