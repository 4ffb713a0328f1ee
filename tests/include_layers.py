#!/usr/bin/env python3
"""The folders of include/dlm/ and src/ are layers: a file may include its
own folder's headers and those of the layers below it, never one above.

Fails naming the file, the line and the edge for every include that goes up
(or sideways into a folder of the same rank), into an undeclared folder, or
outside every folder, and names any cycle the folder graph has.

Usage: include_layers.py [REPOSITORY_ROOT]   (default: this file's ../)
"""
import os
import re
import sys

# Lowest first. A folder may include only folders that come before it.
LAYERS = [
    "core",      # errors (InputError), the elasticity tensor, small linear algebra, Lanczos
    "lattice",   # FCC layout, springs, stiffness inversion, certificate, the medium on the sites
    "parallel",  # the decomposition over ranks, MPI
    "scene",     # the scene file: grid, sources, receivers, boundaries
    "io",        # file formats: HDF5 output, checkpoints, model files, SEG-Y
    "medium",    # model building: scene -> media per cell -> sites
    "engine",    # state, kernels, halos, absorbers
    "plan",      # the accuracy planner
    "verify",    # exact references (tests and perf only)
    "run",       # the run driver and the command line
]
RANK = {name: i for i, name in enumerate(LAYERS)}
SOURCE_EXTENSIONS = (".hpp", ".cpp", ".tpp", ".h")
INCLUDE = re.compile(r'^\s*#\s*include\s+"dlm/([^"]+)"')


def folder_of(root, path):
    """The layer a file of include/dlm/<folder>/ or src/<folder>/ is in, or
    None for a file directly in include/dlm/ or src/."""
    parts = os.path.relpath(path, root).split(os.sep)
    if parts[0] == "include" and len(parts) >= 4:
        return parts[2]
    if parts[0] == "src" and len(parts) >= 3:
        return parts[1]
    return None


def source_files(root):
    for top in (os.path.join(root, "include", "dlm"), os.path.join(root, "src")):
        for dirpath, _, names in os.walk(top):
            for name in sorted(names):
                if name.endswith(SOURCE_EXTENSIONS):
                    yield os.path.join(dirpath, name)


def find_cycle(edges):
    """A list of folders forming a cycle in {a: {b, ...}}, or None."""
    state = {}

    def visit(node, stack):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == "open":
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt, stack)
                if found:
                    return found
        stack.pop()
        state[node] = "done"
        return None

    for node in sorted(edges):
        if node not in state:
            found = visit(node, [])
            if found:
                return found
    return None


def check(root):
    problems = []
    edges = {}
    witness = {}  # (a, b) -> the first file:line with that edge
    count = 0
    for path in source_files(root):
        rel = os.path.relpath(path, root)
        here = folder_of(root, path)
        if here is None:
            problems.append(f"{rel}: outside every layer folder; declared: {', '.join(LAYERS)}")
            continue
        if here not in RANK:
            problems.append(f"{rel}: folder '{here}' is not a declared layer "
                            f"(tests/include_layers.py, LAYERS)")
            continue
        with open(path, encoding="utf-8", errors="replace") as f:
            for number, line in enumerate(f, 1):
                m = INCLUDE.match(line)
                if not m:
                    continue
                count += 1
                target = m.group(1)
                where = f"{rel}:{number}"
                if "/" not in target:
                    problems.append(f"{where}: includes \"dlm/{target}\", a header outside every "
                                    f"layer folder")
                    continue
                there = target.split("/", 1)[0]
                if there == here:
                    continue
                edges.setdefault(here, set()).add(there)
                witness.setdefault((here, there), where)
                if there not in RANK:
                    problems.append(f"{where}: includes \"dlm/{target}\" from undeclared folder "
                                    f"'{there}'")
                elif RANK[there] > RANK[here]:
                    problems.append(f"{where}: {here} -> {there} (\"dlm/{target}\") goes up: "
                                    f"{there} is above {here} in "
                                    f"{' < '.join(LAYERS)}")
    cycle = find_cycle(edges)
    if cycle:
        steps = [f"{a} -> {b} ({witness[(a, b)]})" for a, b in zip(cycle, cycle[1:])]
        problems.append("include cycle between folders: " + "; ".join(steps))
    return problems, count, edges


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..")
    root = os.path.abspath(root)
    problems, count, edges = check(root)
    if count == 0:
        print(f"include_layers: no #include \"dlm/...\" found under {root}: wrong root?")
        return 1
    for p in problems:
        print(p)
    if problems:
        print(f"include_layers: {len(problems)} problem(s); the layers, lowest first: "
              f"{' < '.join(LAYERS)}")
        return 1
    print(f"include_layers: {count} includes, folder graph acyclic and in the order "
          f"{' < '.join(LAYERS)}")
    for a in sorted(edges, key=RANK.get):
        print(f"  {a} -> {', '.join(sorted(edges[a], key=RANK.get))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
