#!/usr/bin/python3
"""The docs' copies of the generated tables.

A page of docs/ holds a program's table between the lines "<!-- BEGIN generated: NAME -->" and
"<!-- END generated: NAME -->"; the program writes it to RESULTS/NAME/table.md. Running a program
never edits the docs: `refresh` pastes the tables in (make docs-tables), `check` compares them.

    docs-tables.py list                     the blocks: NAME PAGE, one a line
    docs-tables.py check RESULTS [NAME...]  exit 1 when a block differs from its table
    docs-tables.py refresh RESULTS [NAME...]
    docs-tables.py self-test                the comparison's rules on made-up tables

`check` compares cell by cell and skips timing columns (a header with "(ms)", "(us)", "(ns)",
"CPU" or "wall" in it): they differ from run to run by nature. A number marked "~" (a count
that depends on the BLAS the machine provides, as the scoreboard marks the counts of a
controller that runs an optimiser) must be marked in both and agree within 1 %: between the
reference BLAS and OpenBLAS such counts differ by up to 0.1 %. Every other cell must be equal
to the character.
"""
import pathlib
import re
import sys

REPOSITORY = pathlib.Path(__file__).resolve().parent.parent
BEGIN = re.compile(r"^<!-- BEGIN generated: ([A-Za-z0-9_-]+) -->$")
TIMING = re.compile(r"\((ms|us|ns)\)|\bCPU\b|\bwall\b", re.I)
NEAR = re.compile(r"^~(\d+)$")
NEAR_RELATIVE = 0.01


def blocks():
    """{name: page} over docs/*.md; a name in two pages or a block without its end is an error."""
    found = {}
    for page in sorted((REPOSITORY / "docs").glob("*.md")):
        lines = page.read_text(encoding="utf-8").split("\n")
        for i, line in enumerate(lines):
            match = BEGIN.match(line)
            if not match:
                continue
            name = match.group(1)
            if name in found:
                raise SystemExit(f"docs-tables: block '{name}' is in {found[name].name} and {page.name}")
            if f"<!-- END generated: {name} -->" not in lines[i + 1:]:
                raise SystemExit(f"docs-tables: {page.name}: block '{name}' has no end line")
            found[name] = page
    return found


def block_lines(page, name):
    lines = page.read_text(encoding="utf-8").split("\n")
    start = lines.index(f"<!-- BEGIN generated: {name} -->")
    end = lines.index(f"<!-- END generated: {name} -->", start)
    return lines, start, end


def table_lines(results, name):
    file = pathlib.Path(results) / name / "table.md"
    if not file.is_file():
        raise SystemExit(f"docs-tables: no {file} (run the program first)")
    return file.read_text(encoding="utf-8").rstrip("\n").split("\n")


def cells(line):
    return [c.strip() for c in line.strip().strip("|").split("|")] if line.startswith("|") else None


def cells_agree(docs, generated):
    """Equal to the character, or both "~N" within NEAR_RELATIVE of each other."""
    if docs == generated:
        return True
    a, b = NEAR.match(docs), NEAR.match(generated)
    if not (a and b):
        return False
    x, y = int(a.group(1)), int(b.group(1))
    return abs(x - y) <= NEAR_RELATIVE * max(x, y)


def differences(docs, generated):
    """Lines that differ outside timing columns, as (line number in the block, docs, generated).
    A table's timing columns are named by its header, the first of its lines."""
    found = []
    if len(docs) != len(generated):
        found.append((0, f"{len(docs)} lines", f"{len(generated)} lines"))
    timing, in_table = set(), False
    for number, (a, b) in enumerate(zip(docs, generated), start=1):
        row_a, row_b = cells(a), cells(b)
        if row_b is not None and not in_table:
            timing = {k for k, c in enumerate(row_b) if TIMING.search(c)}
        in_table = row_b is not None
        if row_a is None or row_b is None or len(row_a) != len(row_b):
            if a != b:
                found.append((number, a, b))
        elif not all(cells_agree(x, y) for k, (x, y) in enumerate(zip(row_a, row_b))
                     if k not in timing):
            found.append((number, a, b))
    return found


def check(results, names):
    failed = 0
    for name, page in names.items():
        lines, start, end = block_lines(page, name)
        problems = differences(lines[start + 1:end], table_lines(results, name))
        for number, a, b in problems[:5]:
            print(f"docs/{page.name} block '{name}' line {number}:\n  docs:      {a}\n  generated: {b}")
        if problems:
            failed += 1
            print(f"docs/{page.name} block '{name}': {len(problems)} lines differ "
                  f"(make docs-tables refreshes it)")
        else:
            print(f"docs/{page.name} block '{name}': equal to {name}/table.md apart from timings")
    return 1 if failed else 0


def refresh(results, names):
    for name, page in names.items():
        lines, start, end = block_lines(page, name)
        text = "\n".join(lines[:start + 1] + table_lines(results, name) + lines[end:])
        if text != page.read_text(encoding="utf-8"):
            page.write_text(text, encoding="utf-8")
            print(f"docs-tables: docs/{page.name} block '{name}' now holds {name}/table.md")
    return 0


def self_test():
    """Each rule of `differences` once each way; exit 1 naming the first that does not hold."""
    header = ["| case | steps | CPU (ms) |", "|---|---:|---:|"]
    cases = [
        ("equal rows", ["| a | 100 | 1.0 |"], ["| a | 100 | 1.0 |"], 0),
        ("a timing column differs", ["| a | 100 | 1.0 |"], ["| a | 100 | 2.5 |"], 0),
        ("an unmarked count differs by one", ["| a | 100 | 1.0 |"], ["| a | 101 | 1.0 |"], 1),
        ("a marked count within 1 %", ["| a | ~11084 | 1.0 |"], ["| a | ~11095 | 1.0 |"], 0),
        ("a marked count beyond 1 %", ["| a | ~11084 | 1.0 |"], ["| a | ~11300 | 1.0 |"], 1),
        ("a mark on one side only", ["| a | 11084 | 1.0 |"], ["| a | ~11084 | 1.0 |"], 1),
        ("a text cell differs", ["| a | 100 | 1.0 |"], ["| b | 100 | 1.0 |"], 1),
        ("a line more", ["| a | 100 | 1.0 |"], ["| a | 100 | 1.0 |", "| b | 1 | 1.0 |"], 1),
    ]
    for what, docs, generated, expected in cases:
        found = len(differences(header + docs, header + generated))
        if found != expected:
            print(f"docs-tables self-test: {what}: {found} differences, expected {expected}")
            return 1
    print(f"docs-tables self-test: {len(cases)} cases hold")
    return 0


def main(argv):
    if argv == ["self-test"]:
        return self_test()
    if not argv or argv[0] not in ("list", "check", "refresh") or (argv[0] != "list" and len(argv) < 2):
        print(__doc__.strip().split("\n\n")[2], file=sys.stderr)
        return 2
    every = blocks()
    if argv[0] == "list":
        for name, page in every.items():
            print(name, f"docs/{page.name}")
        return 0
    chosen = argv[2:] or list(every)
    unknown = [n for n in chosen if n not in every]
    if unknown:
        print(f"docs-tables: no block named {', '.join(unknown)} (known: {', '.join(every)})",
              file=sys.stderr)
        return 2
    names = {n: every[n] for n in chosen}
    return check(argv[1], names) if argv[0] == "check" else refresh(argv[1], names)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
