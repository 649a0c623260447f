#!/usr/bin/python3
"""Compares every subcommand's --help with its table in docs/cli.md.

  check_cli_docs.py path/to/seegrasp docs/cli.md

For each subcommand `seegrasp --help` lists, the options (and positional arguments) its --help
shows must be exactly those of the table under the heading "## `seegrasp SUBCOMMAND`" in the docs
(first column, the option's name in backquotes), and the docs must describe no subcommand the
binary lacks. Prints what differs and exits 1; exits 0 when they agree. Run by ctest
(cli_help_matches_docs).
"""
import re
import subprocess
import sys


def help_text(cli, *args):
    return subprocess.run([cli, *args, "--help"], capture_output=True, text=True,
                          check=True).stdout


def subcommands(cli):
    text = help_text(cli)
    names, listing = [], False
    for line in text.splitlines():
        if line.startswith("Subcommands:"):
            listing = True
        elif listing and re.match(r"^  [a-z]", line):
            names.append(line.split()[0])
    return names


def options_in_help(cli, sub):
    names, section = set(), None
    for line in help_text(cli, sub).splitlines():
        if re.match(r"^[A-Z][a-z]+:", line):
            section = line.split(":")[0]
            continue
        m = re.match(r"^  (?:-\w,)?(--[a-z0-9-]+)", line)
        if m and m.group(1) != "--help":
            names.add(m.group(1))
        elif section == "Positionals":
            m = re.match(r"^  ([a-z_]+)\b", line)
            if m:
                names.add(m.group(1))
    return names


def options_in_docs(path):
    tables, current = {}, None
    for line in open(path, encoding="utf-8"):
        m = re.match(r"^## `seegrasp ([a-z]+)`", line)
        if m:
            current = m.group(1)
            tables[current] = set()
            continue
        if line.startswith("## "):
            current = None
        if current and line.startswith("| `"):
            m = re.match(r"^\| `([^` ]+)", line)
            if m:
                tables[current].add(m.group(1))
    return tables


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    cli, docs = sys.argv[1], sys.argv[2]
    documented = options_in_docs(docs)
    problems = []
    subs = subcommands(cli)
    for sub in subs:
        shown = options_in_help(cli, sub)
        if sub not in documented:
            problems.append(f"{sub}: no table in {docs}")
            continue
        for name in sorted(shown - documented[sub]):
            problems.append(f"{sub}: {name} is in --help but not in {docs}")
        for name in sorted(documented[sub] - shown):
            problems.append(f"{sub}: {name} is in {docs} but not in --help")
    for sub in sorted(set(documented) - set(subs)):
        problems.append(f"{sub}: documented in {docs}, but the binary has no such subcommand")
    for p in problems:
        print(p)
    print(f"check_cli_docs: {len(subs)} subcommands, {len(problems)} differences")
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
