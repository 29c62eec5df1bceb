#!/usr/bin/env python3
"""Generate the command-line reference page (docs/reference/cli.md) from regiontrack's help.

The page is the text of `regiontrack --help` and of every subcommand's `--help`, as the
binary prints it, between a fixed introduction and the table of exit statuses. It prints the
page on standard output, writes it with --out, or, with --check, compares it with a committed
page and exits 1 when they differ (the page has drifted from the program: regenerate it).

    tools/docs_cli.py --binary build/app/regiontrack --out docs/reference/cli.md
    tools/docs_cli.py --binary build/app/regiontrack --check docs/reference/cli.md
"""
import argparse
import difflib
import os
import re
import subprocess
import sys

INTRO = """\
# Command line

*This page is generated from the program's own help by `tools/docs_cli.py` (do not edit it by
hand: `tools/docs_cli.py --binary build/app/regiontrack --out docs/reference/cli.md`;
`tools/docs.sh` fails when it no longer matches the binary).*

Every command validates its options before doing anything: a bad value exits with status 2,
prints `error: --option: rule (got 'value')` and writes nothing. Scene keys can be overridden on the
command line with `--set key.path=value`, checked exactly like the file
([scene keys](scenes.md#overrides)).
"""

OUTRO = """\
## Exit status

Every command uses the same statuses (`app/common/exit_status.h`):

| status | meaning |
|---|---|
| `0` | the command did what it was asked; for `run`, the run completed (its verdict, success or not, is in `summary.json`); for `check`, the directory is `ok` |
| `1` | an I/O or internal error (the message names the file and the reason); for `check`, the directory is `partial` or `mixed` |
| `2` | bad input: a scene or study file, or the command line; the message is `file:line:column: key.path: rule` or `--option: rule`, and nothing is written |
| `3` | the run stopped early (divergence, a non-finite value, a pair within the safe distance, a robot out of bounds): the outputs are still written, with the reason in `failure_reason` |
| `129`, `130`, `143` | stopped by SIGHUP, SIGINT or SIGTERM (128 + the signal): the process's temporaries and the frames it wrote are removed, ffmpeg is stopped, earlier outputs are untouched |

## Environment

| variable | effect |
|---|---|
| `REGIONTRACK_MEMORY_LIMIT=BYTES` | the memory budget a scene or study is checked against at load (default: the machine's physical memory); a finite number > 0 |
| `REGIONTRACK_MODULE_DIR=DIR` | where the renderer (`regiontrack_osmesa.so`) and MPI (`regiontrack_mpi.so`) modules are looked for; default: next to the binary, then `bin/../lib/regiontrack/`; when set, an existing directory |

Every variable is parsed strictly: a value that is not what the table says is an error naming
the variable and the value (exit 2), never ignored.
"""


def help_text(binary, args):
    result = subprocess.run([binary, *args, "--help"], capture_output=True, text=True,
                            check=False)
    if result.returncode != 0:
        raise RuntimeError(f"{binary} {' '.join(args)} --help exited {result.returncode}: "
                           f"{result.stderr.strip()}")
    # the usage line names the binary as it was called: name it as a user types it
    text = result.stdout.replace(binary, "regiontrack")
    return "\n".join(line.rstrip() for line in text.strip().splitlines())


def subcommands(top_help):
    names, inside = [], False
    for line in top_help.splitlines():
        if line.startswith("Subcommands:"):
            inside = True
            continue
        if inside:
            match = re.match(r"^  (\S+)\s", line)
            if match:
                names.append(match.group(1))
            elif line and not line.startswith(" "):
                inside = False
    return names


def page(binary):
    top = help_text(binary, [])
    parts = [INTRO, "## regiontrack\n", "```text\n" + top + "\n```\n"]
    for name in subcommands(top):
        text = help_text(binary, [name])
        summary = text.splitlines()[0] if text else ""
        parts.append(f"## regiontrack {name}\n\n{summary}\n")
        parts.append("```text\n" + text + "\n```\n")
    parts.append(OUTRO)
    return "\n".join(parts)


def main():
    parser = argparse.ArgumentParser(
        description="Generate the command-line reference page from regiontrack's --help "
        "texts (printed on standard output unless --out or --check is given).")
    parser.add_argument("--binary", default="build/app/regiontrack",
                        help="the regiontrack binary to ask (default: build/app/regiontrack)")
    target = parser.add_mutually_exclusive_group()
    target.add_argument("--out", help="write the page to this file")
    target.add_argument("--check", metavar="PAGE",
                        help="compare with this committed page; exit 1 when it differs")
    args = parser.parse_args()
    if not os.access(args.binary, os.X_OK):
        print(f"docs_cli.py: {args.binary}: not an executable (build it first)", file=sys.stderr)
        return 2
    text = page(args.binary)
    if args.check:
        with open(args.check, encoding="utf-8") as f:
            committed = f.read()
        if committed != text:
            sys.stderr.writelines(difflib.unified_diff(
                committed.splitlines(True), text.splitlines(True), args.check, "generated"))
            print(f"docs_cli.py: {args.check} does not match {args.binary}'s help; regenerate: "
                  f"tools/docs_cli.py --binary {args.binary} --out {args.check}", file=sys.stderr)
            return 1
        print(f"docs_cli.py: {args.check} matches {args.binary}'s help")
        return 0
    if args.out:
        with open(args.out, "w", encoding="utf-8") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
