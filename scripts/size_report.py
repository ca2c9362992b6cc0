#!/usr/bin/env python3
"""Files longer than a limit and functions longer than another, for the code-size targets
(README, "Development"): scripts/size_report.py [--file-lines 450] [--function-lines 80] [DIR...]

A function is a definition at namespace scope: a line at column 0 that opens a signature, down
to the closing brace at column 0 (the tree is clang-formatted, so bodies are indented and a
definition's closing brace is at column 0). Prints one line per finding; exits 1 if any.
"""
import argparse
import pathlib
import re
import sys

NOT_A_FUNCTION = re.compile(r"(namespace|struct|class|enum|union|extern|using|template|typedef|static_assert)\b")


def functions(lines):
    """(first line, length, signature) of each function definition at namespace scope."""
    i = 0
    while i < len(lines):
        line = lines[i]
        if line[:1] not in ("", " ", "#", "/", "}") and "(" in line and not NOT_A_FUNCTION.match(line):
            k = i
            while k < len(lines) and not lines[k].rstrip().endswith(("{", ";")):
                k += 1
            if k < len(lines) and lines[k].rstrip().endswith("{") and "=" not in line.split("(")[0]:
                j = k + 1
                while j < len(lines) and not lines[j].startswith("}"):
                    j += 1
                yield i + 1, j - i + 1, line.strip()
                i = j
        i += 1


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--file-lines", type=int, default=450)
    parser.add_argument("--function-lines", type=int, default=80)
    parser.add_argument("dirs", nargs="*", default=["perception", "control", "sim"])
    args = parser.parse_args()
    root = pathlib.Path(__file__).resolve().parent.parent
    found = 0
    for d in args.dirs:
        for path in sorted((root / d).rglob("*")):
            if path.suffix not in (".cc", ".h"):
                continue
            lines = path.read_text().split("\n")
            rel = path.relative_to(root)
            if len(lines) - 1 > args.file_lines:
                print(f"{rel}: {len(lines) - 1} lines (limit {args.file_lines})")
                found += 1
            for first, length, signature in functions(lines):
                if length > args.function_lines:
                    print(f"{rel}:{first}: function of {length} lines (limit {args.function_lines}): {signature[:80]}")
                    found += 1
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
