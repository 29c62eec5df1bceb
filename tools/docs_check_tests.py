#!/usr/bin/env python3
"""Checks that every test docs/reliability.md names as backing a guarantee exists in a build.

The second column of each table row ("backed by") names ctest tests in backticks: a GoogleTest
name `Suite.Test` (or `Suite.*`), a parameterised one written without its instance prefix and
index (`Rules/BadInput.X` matches `Rules/BadInput.X/0`), or a ctest name (`python.test_module`).
File names (tests/..., tools/...) are not tests and are skipped. Exit 1 naming every test that
the build does not have, so the page cannot name a test that was renamed or removed.

  tools/docs_check_tests.py BUILD_DIR [--page docs/reliability.md]
"""
import argparse
import fnmatch
import os
import re
import subprocess
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def ctest_names(build):
    out = subprocess.run(["ctest", "--test-dir", build, "-N"], capture_output=True, text=True,
                         check=True).stdout
    return [m.group(1) for m in re.finditer(r"^\s*Test\s+#\d+: (\S+)", out, re.M)]


def backing_names(page):
    names = []
    with open(page) as f:
        for number, line in enumerate(f, 1):
            if not line.startswith("|"):
                continue
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if len(cells) < 2 or set(cells[-1]) <= set("-: "):
                continue
            for token in re.findall(r"`([^`]+)`", cells[-1]):
                if "." not in token or token.startswith(("tests/", "tools/")):
                    continue  # a file, not a test
                names.append((number, token))
    return names


def found(name, tests):
    patterns = [name, name + "/*", "*/" + name, "*/" + name + "/*"]
    return any(fnmatch.fnmatchcase(t, p) for t in tests for p in patterns)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("build", help="a configured build directory (ctest -N lists its tests)")
    parser.add_argument("--page", default=os.path.join(REPO, "docs", "reliability.md"),
                        help="the page to check (default: docs/reliability.md)")
    args = parser.parse_args()
    tests = ctest_names(args.build)
    names = backing_names(args.page)
    missing = [(n, t) for n, t in names if not found(t, tests)]
    for number, token in missing:
        print(f"{os.path.relpath(args.page, REPO)}:{number}: `{token}` is not a test of {args.build}")
    if missing:
        return 1
    print(f"docs_check_tests.py: the {len(names)} tests {os.path.relpath(args.page, REPO)} names all exist")
    return 0


if __name__ == "__main__":
    sys.exit(main())
