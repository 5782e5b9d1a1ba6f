#!/usr/bin/env python3
"""Lists every results file that docs/*.md and README.md cite (bench/results/...) and fails
when a cited path is not a file of the repository (in git's index or committed in HEAD), or
when a doc still labels a figure "no committed results file" or "measured by hand": a figure
either cites its results file, names the bench command that remeasures it, or goes.

Usage: bench/doc_sources.py [--list]    (from anywhere in the checkout)

A citation is any `bench/results/NAME` in the text (links such as ../bench/results/x.png
included). A `*` in NAME is a glob that must match at least one tracked file; a name
followed by `<`, `{` or `$` is a template (bench/results/vtk_compare-<commit>.md) and is
listed but not checked; the bare folder `bench/results/` is not a citation. Prints one line per missing path, DOC:LINE: PATH, and exits 1 if
there is any; --list also prints every citation found. The labels are matched case-insensitively
on each line, one line DOC:LINE: "PHRASE" each, and also exit 1. Exits 0 when all exist and no
label is left.
"""
import fnmatch
import pathlib
import re
import subprocess
import sys

CITE = re.compile(r"bench/results/([A-Za-z0-9_.*+\-/]*)")
# a figure labelled so has no source; see the docstring
LABELS = ("no committed results file", "measured by hand")


def main() -> int:
    listing = "--list" in sys.argv[1:]
    root = pathlib.Path(
        subprocess.run(["git", "rev-parse", "--show-toplevel"], capture_output=True, text=True, check=True,
                       cwd=pathlib.Path(__file__).resolve().parent).stdout.strip())
    tracked = set(subprocess.run(["git", "ls-files", "-z"], capture_output=True, text=True, check=True,
                                 cwd=root).stdout.split("\0"))
    # files committed through another index (the default one may lag HEAD)
    head = subprocess.run(["git", "ls-tree", "-r", "-z", "--name-only", "HEAD"], capture_output=True, text=True,
                          cwd=root)
    if head.returncode == 0:
        tracked |= set(head.stdout.split("\0"))
    docs = sorted(root.glob("docs/*.md")) + [root / "README.md"]
    missing = cited = labelled = 0
    for doc in docs:
        rel = doc.relative_to(root)
        for number, line in enumerate(doc.read_text(encoding="utf-8").splitlines(), 1):
            for phrase in LABELS:
                if phrase in line.lower():
                    labelled += 1
                    print(f"{rel}:{number}: \"{phrase}\": cite a committed results file, name the bench "
                          "command, or remove the figure")
            for m in CITE.finditer(line):
                name = m.group(1).rstrip(".-/")
                if not name:  # the folder itself
                    continue
                if line[m.end():m.end() + 1] in ("<", "{", "$"):
                    if listing:
                        print(f"{rel}:{number}: bench/results/{m.group(1)}... (a template, not checked)")
                    continue
                path = "bench/results/" + name
                cited += 1
                if "*" in path:
                    ok = any(fnmatch.fnmatchcase(t, path) for t in tracked)
                else:
                    ok = path in tracked
                if listing:
                    print(f"{rel}:{number}: {path}{'' if ok else '  MISSING'}")
                if not ok:
                    missing += 1
                    if not listing:
                        print(f"{rel}:{number}: {path} is cited but is not a file of the repository")
    print(f"doc_sources: {cited} citations of bench/results in {len(docs)} files, {missing} missing, "
          f"{labelled} figures labelled without a source", file=sys.stderr)
    return 1 if missing or labelled else 0


if __name__ == "__main__":
    sys.exit(main())
