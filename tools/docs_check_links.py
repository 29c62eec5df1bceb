#!/usr/bin/env python3
"""Check every internal link, anchor and image of a built documentation site.

mkdocs --strict refuses a link to a missing page; this also refuses a link to a missing
anchor (page.html#no-such-heading, or #no-such-heading on the same page) and an image that
is not in the site. Exit status 0 when every target exists, 1 otherwise (each broken link is
printed as SOURCE_PAGE: TARGET: reason), 2 for a bad command line.

    tools/docs_check_links.py build/docs-site
"""
import argparse
import html.parser
import os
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


def main():
    parser = argparse.ArgumentParser(
        description="Check the internal links, anchors and images of a built site "
        "(exit 1 on any broken one).")
    parser.add_argument("site", help="the built site's directory (mkdocs build -d DIR)")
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
    checked = sum(len(p.links) for p in pages.values())
    print(f"docs_check_links.py: {len(pages)} pages, {checked} links and images, "
          f"{len(broken)} broken")
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
