#!/usr/bin/env python3
"""Lists the longest Rust functions under the given directories (default: src crates),
tests excluded: `scripts/longest-functions.py [-n 10] [DIR ...]`.

A function's length is the number of lines from its `fn` line to its closing brace. Braces in
strings, chars and comments are skipped, which is enough for this code base (it has no raw
strings with braces in function bodies)."""

import os
import re
import sys

FN = re.compile(r"^\s*(?:pub(?:\([^)]*\))?\s+)?(?:const\s+)?(?:async\s+)?fn\s+(\w+)")


def strip(line):
    """The line without string and char literals and // comments."""
    line = re.sub(r'"(?:\\.|[^"\\])*"', '""', line)
    line = re.sub(r"'(?:\\.|[^'\\])'", "''", line)
    return line.split("//", 1)[0]


def functions(path):
    lines = open(path, encoding="utf-8").read().split("\n")
    in_tests = None
    for i, line in enumerate(lines):
        if re.match(r"^\s*#\[cfg\(test\)\]", line):
            in_tests = i
        m = FN.match(line)
        if not m or (in_tests is not None and i > in_tests):
            continue
        depth, opened = 0, False
        for j in range(i, len(lines)):
            s = strip(lines[j])
            if not opened and ";" in s and "{" not in s:
                break  # a declaration without a body (trait method)
            for c in s:
                if c == "{":
                    depth += 1
                    opened = True
                elif c == "}":
                    depth -= 1
            if opened and depth == 0:
                yield (j - i + 1, m.group(1), path, i + 1)
                break


def main(argv):
    n = 5
    if len(argv) > 1 and argv[1] == "-n":
        n = int(argv[2])
        argv = argv[:1] + argv[3:]
    roots = argv[1:] or ["src", "crates"]
    found = []
    for root in roots:
        for dirpath, _, files in os.walk(root):
            if "/tests" in dirpath or dirpath.endswith("tests"):
                continue
            for f in files:
                if f.endswith(".rs") and f != "tests.rs":
                    found.extend(functions(os.path.join(dirpath, f)))
    for length, name, path, line in sorted(found, reverse=True)[:n]:
        print(f"{length:5d}  {name}  {path}:{line}")


if __name__ == "__main__":
    main(sys.argv)
