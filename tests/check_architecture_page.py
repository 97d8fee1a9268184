#!/usr/bin/python3
"""docs/architecture.md's table of layers names every layer and, in each layer's row, every source
and private header of core/src/LAYER/ and every public header of core/include/ctol/LAYER/, so
the page cannot leave a file out. Exit 1, naming what is missing or stale.
Usage: check_architecture_page.py [REPOSITORY]
"""
import pathlib
import re
import sys


def layer_rows(page_text):
    """{layer: row text} of the table whose header starts with '| layer |'."""
    rows, in_table = {}, False
    for line in page_text.split("\n"):
        if line.startswith("| layer |"):
            in_table = True
            continue
        if in_table and not line.startswith("|"):
            break
        if in_table and not line.startswith("|---"):
            rows[line.strip("|").split("|")[0].strip()] = line
    return rows


def main() -> int:
    repository = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).parent.parent)
    core = repository / "core"
    rows = layer_rows((repository / "docs" / "architecture.md").read_text(encoding="utf-8"))
    layers = sorted(p.name for p in (core / "src").iterdir() if p.is_dir())
    layers += sorted(p.name for p in (core / "include" / "ctol").iterdir()
                     if p.is_dir() and p.name not in layers)
    problems = [f"docs/architecture.md: no row for layer '{layer}'" for layer in layers if layer not in rows]
    problems += [f"docs/architecture.md: row '{name}' is no layer folder" for name in rows if name not in layers]
    for layer in layers:
        row = rows.get(layer)
        if row is None:
            continue
        named = set(re.findall(r"[A-Za-z0-9_]+(?:\.[ch]pp)?", row))
        for source in sorted((core / "src" / layer).glob("*")) if (core / "src" / layer).is_dir() else []:
            if source.suffix in (".cpp", ".hpp") and source.name not in named:
                problems.append(f"docs/architecture.md, row '{layer}': no {source.name}")
        present = {f.name for f in (core / "src" / layer).glob("*")} if (core / "src" / layer).is_dir() else set()
        for name in sorted(n for n in named if n.endswith((".cpp", ".hpp")) and n not in present):
            if not (core / "include" / "ctol" / layer / name).exists():
                problems.append(f"docs/architecture.md, row '{layer}': {name} is in no layer folder")
        headers = core / "include" / "ctol" / layer
        for header in sorted(headers.glob("*.hpp")) if headers.is_dir() else []:
            if header.stem not in named and header.name not in named:
                problems.append(f"docs/architecture.md, row '{layer}': no public header {header.stem}")
    for line in problems:
        print(line)
    print(f"check_architecture_page: {len(layers)} layers, {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
