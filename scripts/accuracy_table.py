#!/usr/bin/env python3
"""The accuracy table: one Markdown row per sequence and detector, from the
JSON that `placerec eval --json` prints (scripts/accuracy.sh saves it as
OUT/<sequence>.json; the file's name names the sequence in the table).

    python3 scripts/accuracy_table.py OUT/castle-P30.json OUT/tour.json ...

Standard library only. A missing or non-numeric field shows as "-". Exits 1,
after printing the rows it could, when a file cannot be read, is not JSON or
has no "methods" list.
"""
import json
import os
import sys

HEADER = ("sequence", "detector", "R@100%P", "true / false", "descriptors stored",
          "KB / stored scene", "median decision ms")
RIGHT = (False, False, True, True, True, True, True)  # numbers right-aligned


def number(method, key):
    """The field as a number, or None when absent, null or not a number."""
    value = method.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return value


def fixed(value, digits):
    return "-" if value is None else f"{value:.{digits}f}"


def count(value):
    return "-" if value is None else str(round(value))


def kb_per_scene(method):
    memory, scenes = number(method, "memory_bytes"), number(method, "scenes_stored")
    return None if memory is None or not scenes else memory / scenes / 1024


def percent(value):
    return "-" if value is None else f"{100 * value:.1f}%"


def row(sequence, method):
    return (sequence, str(method.get("name", "-")),
            fixed(number(method, "recall_at_full_precision"), 2),
            f'{count(number(method, "true"))} / {count(number(method, "false"))}',
            percent(number(method, "stored_fraction")),
            fixed(kb_per_scene(method), 1),
            fixed(number(method, "median_decision_ms"), 1))


def methods_of(path):
    """The methods list of one eval JSON file; raises ValueError saying why not."""
    try:
        with open(path, encoding="utf-8") as f:
            report = json.load(f)
    except OSError as e:
        raise ValueError(f"cannot read: {e.strerror}") from e
    except json.JSONDecodeError as e:
        raise ValueError(f"not JSON: {e}") from e
    methods = report.get("methods") if isinstance(report, dict) else None
    if not isinstance(methods, list) or not all(isinstance(m, dict) for m in methods):
        raise ValueError('no "methods" list of objects')
    return methods


def markdown(rows):
    widths = [max(len(r[i]) for r in [HEADER, *rows]) for i in range(len(HEADER))]

    def line(cells):
        padded = (c.rjust(w) if right else c.ljust(w) for c, w, right in zip(cells, widths, RIGHT))
        return "| " + " | ".join(padded) + " |"

    rule = "| " + " | ".join("-" * (w - 1) + (":" if right else "-") for w, right in zip(widths, RIGHT)) + " |"
    return "\n".join([line(HEADER), rule, *(line(r) for r in rows)])


def main(paths):
    rows, ok = [], True
    for path in paths:
        sequence = os.path.splitext(os.path.basename(path))[0]
        try:
            rows.extend(row(sequence, m) for m in methods_of(path))
        except ValueError as e:
            print(f"accuracy_table: {path}: {e}", file=sys.stderr)
            ok = False
    print(markdown(rows))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
