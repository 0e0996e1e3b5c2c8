#!/usr/bin/env python3
"""Compares two layout.json files: prints every key the newer one added and every value that
changed or went missing. Exit 0 when the newer one differs only by added fields.

    python3 scripts/layout_diff.py OLD/layout.json NEW/layout.json
"""
import json
import sys


def walk(old, new, path, added, changed):
    if isinstance(old, dict) and isinstance(new, dict):
        for k in old:
            if k not in new:
                changed.append(f"{path}.{k}: missing")
            else:
                walk(old[k], new[k], f"{path}.{k}", added, changed)
        for k in new:
            if k not in old:
                added.add(f"{path}.{k}" if not path.endswith("]") else f"{path.split('[')[0]}[].{k}")
    elif isinstance(old, list) and isinstance(new, list):
        if len(old) != len(new):
            changed.append(f"{path}: length {len(old)} -> {len(new)}")
        for i, (a, b) in enumerate(zip(old, new)):
            walk(a, b, f"{path}[{i}]", added, changed)
    elif old != new:
        changed.append(f"{path}: {old!r} -> {new!r}")


def main():
    old = json.load(open(sys.argv[1]))
    new = json.load(open(sys.argv[2]))
    added, changed = set(), []
    walk(old, new, "", added, changed)
    for a in sorted(added):
        print(f"added   {a}")
    for c in changed:
        print(f"CHANGED {c}")
    print(f"{len(added)} added field paths, {len(changed)} changed values")
    sys.exit(1 if changed else 0)


if __name__ == "__main__":
    main()
