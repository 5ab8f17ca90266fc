#!/usr/bin/python3
"""The dependency order of src/hopperdem's folders (docs/ARCHITECTURE.md), checked: a file may
include its own folder's headers and those of folders below it, never one above.

    scripts/check_layers.py [ROOT]     # exit 1 and name each include that runs upward

The order is the list LAYERS below, lowest first; ARCHITECTURE.md shows the same list. The test
suite runs this (ctest: Architecture.LowerFolderNeverIncludesAHigherOne)."""
import pathlib
import re
import sys

# Lowest first. Each folder may include itself and those before it.
LAYERS = ["math", "particles", "contact", "parallel", "neighbor", "geometry", "io", "sim", "measure", "session"]
INCLUDE = re.compile(r'^\s*#\s*include\s+"hopperdem/([a-z_]+)/', re.M)


def violations(root):
    # Files directly in src/hopperdem/ (errors.hpp) are the foundation: they include no folder.
    source = pathlib.Path(root) / "src" / "hopperdem"
    found, files = [], 0
    for path in sorted(source.rglob("*")):
        if not path.is_file() or path.suffix not in (".hpp", ".cpp", ".h"):
            continue
        files += 1
        parts = path.relative_to(source).parts
        folder = parts[0] if len(parts) > 1 else None
        if folder is None:
            if INCLUDE.search(path.read_text()):
                found.append(f"{path}: a foundation file (directly in src/hopperdem/) includes a folder")
            continue
        if folder not in LAYERS:
            found.append(f"{path}: folder '{folder}' is not in the layer order (scripts/check_layers.py LAYERS)")
            continue
        text = path.read_text()
        for match in INCLUDE.finditer(text):
            included = match.group(1)
            line = text.count("\n", 0, match.start()) + 1
            if included not in LAYERS:
                found.append(f"{path}:{line}: includes folder '{included}', which is not in the layer order")
            elif LAYERS.index(included) > LAYERS.index(folder):
                found.append(f"{path}:{line}: {folder}/ includes {included}/, a higher layer "
                             f"(order: {' → '.join(LAYERS)})")
    return found, files


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parent.parent
    found, files = violations(root)
    for line in found:
        print(line)
    print(f"check_layers: {files} files, {len(found)} upward includes")
    return 1 if found or files == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
