#!/usr/bin/env python3
"""A shared sequence as a robot that stands still would send it: every frame
twice, the copy GAP seconds after the original (default 5), with the ground
truth and the ambiguous pairs widened to both copies (and the copies of a
frame a pair of the same place). What core/README.md's "Rehearsal" figures
were measured on:

    python3 scripts/standing_still.py ../shared/data/strecha-768/tour /tmp/tour-still
    build/bin/placerec eval --sequence /tmp/tour-still/sequence.txt [--no-rehearsal]

Standard library only; the photos are named by absolute path, not copied.
"""
import os
import sys


def frames(folder):
    rows = []
    for line in open(os.path.join(folder, "sequence.txt")):
        if not line.strip() or line.startswith("#"):
            continue
        index, path, robot, t = line.split()[:4]
        rows.append((int(index), os.path.abspath(os.path.join(folder, path)), robot, float(t)))
    return rows


def pairs(path):
    if not os.path.exists(path):
        return []
    return [tuple(map(int, line.split()[:2])) for line in open(path) if line.strip() and not line.startswith("#")]


def main(argv):
    if len(argv) not in (3, 4):
        print(__doc__.strip(), file=sys.stderr)
        return 2
    source, out = argv[1], argv[2]
    gap = float(argv[3]) if len(argv) == 4 else 5.0
    os.makedirs(out, exist_ok=True)
    rows = frames(source)
    with open(os.path.join(out, "sequence.txt"), "w") as f:
        f.write("# %s with every frame sent twice, %g s apart (a robot standing still)\n" % (source, gap))
        f.write("# index path robot_id t_seconds\n")
        for index, path, robot, t in rows:
            f.write("%d %s %s %.3f\n" % (2 * index, path, robot, t))
            f.write("%d %s %s %.3f\n" % (2 * index + 1, path, robot, t + gap))
    for name, extra in (("gt_pairs.txt", [(i, i) for i, _, _, _ in rows]), ("ambiguous_pairs.txt", [])):
        with open(os.path.join(out, name), "w") as f:
            f.write("# i j: %s of %s, each frame's two copies\n" % (name, source))
            for a, b in pairs(os.path.join(source, name)) + extra:
                both = {(x, y) for x in (2 * a, 2 * a + 1) for y in (2 * b, 2 * b + 1) if x < y}
                for x, y in sorted(both):
                    f.write("%d %d\n" % (x, y))
    print("%s: %d frames" % (os.path.join(out, "sequence.txt"), 2 * len(rows)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
