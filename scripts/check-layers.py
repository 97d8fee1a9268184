#!/usr/bin/python3
"""No layer of the core includes a higher one (docs/architecture.md).

A file's layer is its folder: core/src/LAYER/* and core/include/ctol/LAYER/*.hpp. The umbrella
header core/include/ctol/ctol.hpp belongs to no layer and includes every public header but the
MPI engine's; every other header sits in a layer's folder. Exit 1, naming each offending include
or file.
Usage: check-layers.py [REPOSITORY] (default: the repository this script is in).
"""
import pathlib
import re
import sys

# Lowest first: a layer may include its own headers and those of the layers before it.
LAYERS = ["foundation", "results", "linalg", "model", "reference", "control", "inversion",
          "controllers", "simulation", "analysis", "scenario", "sweep", "studies", "falsification",
          "scoreboard"]
UMBRELLA = "ctol.hpp"
NOT_IN_UMBRELLA = {"sweep/sweep_mpi.hpp"}  # needs MPI; built for the suite, not installed
INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]ctol/([A-Za-z0-9_]+)/[A-Za-z0-9_]+\.hpp[>"]', re.M)


def layer_files(root: pathlib.Path):
    """(file, its layer's folder name) for every source and public header; stray headers apart."""
    files, stray = [], []
    for path in sorted((root / "src").glob("*/*")) + sorted((root / "include" / "ctol").glob("*/*")):
        if path.suffix in (".cpp", ".hpp"):
            files.append((path, path.parent.name))
    for path in sorted((root / "src").glob("*")) + sorted((root / "include" / "ctol").glob("*")):
        if path.is_file() and path.name != UMBRELLA:
            stray.append(path)
    return files, stray


def umbrella_problems(root: pathlib.Path):
    """The umbrella header's missing and stale includes."""
    folder = root / "include" / "ctol"
    headers = {str(h.relative_to(folder)) for h in folder.glob("*/*.hpp")} - NOT_IN_UMBRELLA
    umbrella = folder / UMBRELLA
    text = umbrella.read_text() if umbrella.exists() else ""
    included = set(re.findall(r'^\s*#\s*include\s*[<"]ctol/([A-Za-z0-9_]+/[A-Za-z0-9_]+\.hpp)[>"]', text,
                              re.M))
    return ([f"core/include/ctol/{UMBRELLA} does not include ctol/{h}" for h in sorted(headers - included)]
            + [f"core/include/ctol/{UMBRELLA} includes ctol/{h}, which does not exist"
               for h in sorted(included - headers)])


def main() -> int:
    repository = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path(__file__).parent.parent
    root = repository.resolve() / "core"
    files, stray = layer_files(root)
    problems = [f"{p.relative_to(root.parent)}: outside every layer's folder" for p in stray]
    rank = {name: i for i, name in enumerate(LAYERS)}
    for path, layer in files:
        if layer not in rank:
            problems.append(f"{path.relative_to(root.parent)}: folder '{layer}' is not a layer")
            continue
        for target in INCLUDE.findall(path.read_text()):
            if target not in rank:
                problems.append(f"{path.relative_to(root.parent)} ({layer}) includes a header of "
                                f"'{target}', which is not a layer")
            elif rank[target] > rank[layer]:
                problems.append(f"{path.relative_to(root.parent)} ({layer}) includes a header of "
                                f"{target}")
    problems += umbrella_problems(root)
    for line in problems:
        print(line)
    print(f"check-layers: {len(files)} files, {len(problems)} problems with the layer order")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
