#!/usr/bin/env python3
"""How well the water forms the figure of data/scenes/stairs_figure.toml (paper Fig. 4).

Reads a dump through `detailflow inspect --frame N --field fill --csv` and prints, per frame,
the mean fill of the lattice cells inside the figure (data/meshes/figure.obj: six boxes), of the
other cells of its bounding box, and the share of the liquid on the platform (x < 0.2 m,
y >= 0.24 m). Cells are 1 cm (dx of the scene).

    python3 tools/stairs_figure_fill.py out/stairs_figure/run.dfd 52,60,87,100

DETAILFLOW names the binary (default: target/release/detailflow).
"""
import os
import subprocess
import sys

BOXES = [  # the boxes of examples/make_meshes.rs, m
    ((0.07, 0.24, 0.10), (0.09, 0.32, 0.14)),
    ((0.11, 0.24, 0.10), (0.13, 0.32, 0.14)),
    ((0.065, 0.33, 0.09), (0.135, 0.40, 0.15)),
    ((0.085, 0.41, 0.105), (0.115, 0.44, 0.135)),
    ((0.035, 0.33, 0.11), (0.055, 0.40, 0.13)),
    ((0.145, 0.33, 0.11), (0.165, 0.40, 0.13)),
]
BOUNDS = ((0.035, 0.24, 0.09), (0.165, 0.44, 0.15))
DX = 0.01


def within(p, lo, hi):
    return all(lo[a] <= p[a] <= hi[a] for a in range(3))


USAGE = "usage: stairs_figure_fill.py DUMP FRAMES (FRAMES: frame numbers separated by commas, e.g. 52,60,87)"


def fail(message):
    """Stop with `message` on stderr and exit status 1 (2 for a wrong command line)."""
    print(f"stairs_figure_fill.py: {message}", file=sys.stderr)
    sys.exit(1)


def main():
    if len(sys.argv) != 3:
        print(USAGE, file=sys.stderr)
        sys.exit(2)
    dump = sys.argv[1]
    try:
        frames = [int(f) for f in sys.argv[2].split(",")]
    except ValueError:
        print(f"FRAMES `{sys.argv[2]}` is not a list of frame numbers\n{USAGE}", file=sys.stderr)
        sys.exit(2)
    exe = os.environ.get("DETAILFLOW", "target/release/detailflow")
    for f in frames:
        try:
            done = subprocess.run(
                [exe, "inspect", dump, "--frame", str(f), "--field", "fill", "--csv"],
                capture_output=True, text=True,
            )
        except OSError as e:
            fail(f"cannot run the detailflow binary `{exe}` ({e.strerror}): build it with "
                 "`cargo build --release` or name it with DETAILFLOW=PATH")
        if done.returncode != 0:
            fail(f"`{exe} inspect` failed on frame {f}: {done.stderr.strip()}")
        rows = done.stdout.splitlines()[1:]
        fig = [0.0, 0]
        box = [0.0, 0]
        plat = total = 0.0
        for line in rows:
            _, x, y, z, v = line.split(",")
            p = tuple((int(c) + 0.5) * DX for c in (x, y, z))
            v = float(v)
            total += v
            if p[0] < 0.2 and p[1] >= 0.24:
                plat += v
            if any(within(p, lo, hi) for lo, hi in BOXES):
                fig[0] += v
                fig[1] += 1
            elif within(p, *BOUNDS):
                box[0] += v
                box[1] += 1
        if fig[1] == 0 or box[1] == 0 or total == 0.0:
            fail(f"{dump}: frame {f} has no lattice cell inside the figure or its box, or no liquid: "
                 "give a dump of data/scenes/stairs_figure.toml (1 cm cells)")
        print(
            f"frame {f}: figure cells {fig[1]}, mean fill {fig[0] / fig[1]:.3f}; rest of its box "
            f"({box[1]} cells) {box[0] / box[1]:.3f}; liquid on the platform {plat / total:.3f}"
        )


if __name__ == "__main__":
    main()
