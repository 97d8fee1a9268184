#!/usr/bin/python3
"""Every metrics.json a program writes carries its provenance block (docs/report.md).

Usage: check_provenance_blocks.py SMOKE_FOLDER PROGRAM...
Each program's smoke run wrote into SMOKE_FOLDER/PROGRAM (CTest's smoke.PROGRAM). Every
metrics.json below it, at any depth (a merge writes shards and their merge), must hold a
"provenance" object with the suite, the build, the libraries, the machine, the date and the
command line; and each program's folder must hold at least one. Exit 1, naming each file or
program that does not.
"""
import json
import pathlib
import sys

KEYS = ("suite", "build", "libraries", "machine", "date_utc", "command_line")
# Programs whose smoke run writes no results folder, and why.
NO_RESULTS = {"check": "--smoke only validates the published values file"}


def problems_of(folder: pathlib.Path, program: str):
    if program in NO_RESULTS:
        return []
    files = sorted(folder.glob("**/metrics.json"))
    if not files:
        return [f"{program}: no metrics.json under {folder}"]
    found = []
    for file in files:
        try:
            block = json.loads(file.read_text(encoding="utf-8")).get("provenance")
        except (OSError, ValueError, AttributeError) as error:
            found.append(f"{file}: not a JSON object ({error})")
            continue
        if not isinstance(block, dict):
            found.append(f"{file}: no provenance block")
            continue
        missing = [k for k in KEYS if k not in block]
        if missing:
            found.append(f"{file}: provenance without {', '.join(missing)}")
    return found


def main(argv) -> int:
    if len(argv) < 2:
        print(__doc__.strip().split("\n\n")[1], file=sys.stderr)
        return 2
    smoke = pathlib.Path(argv[0])
    problems = []
    for program in argv[1:]:
        problems += problems_of(smoke / program, program)
    for line in problems:
        print(line)
    print(f"check_provenance_blocks: {len(argv) - 1} programs, {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
