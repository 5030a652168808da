"""Compares two snapshot directories of tests/tools/snapshot_outputs.sh number by number.

usage: python3 tests/tools/compare_snapshots.py BEFORE AFTER

Prints, for each file that differs, the largest relative difference of its numbers and
where it is; any difference that is not numeric (a word, a count of fields) is printed
as such. Exits 1 if a file differs beyond --tolerance (relative, default 1e-12).
"""
import argparse
import os
import re
import sys

NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?0x[0-9a-fA-Fp.+-]+")


def tokens(text):
    parts = re.split(r"(%s)" % NUMBER.pattern, text)
    return parts[1::2], parts[0::2]


def value(tok):
    if "0x" in tok:
        return float.fromhex(tok)
    return float(tok)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--tolerance", type=float, default=1e-12)
    args = ap.parse_args()
    worst_all = 0.0
    failed = False
    for name in sorted(os.listdir(args.before)):
        a_path, b_path = os.path.join(args.before, name), os.path.join(args.after, name)
        if not os.path.exists(b_path):
            print(f"{name}: missing after")
            failed = True
            continue
        a, b = open(a_path, errors="replace").read(), open(b_path, errors="replace").read()
        if a == b:
            continue
        (na, ta), (nb, tb) = tokens(a), tokens(b)
        if ta != tb or len(na) != len(nb):
            print(f"{name}: differs in its text, not only in its numbers")
            failed = True
            continue
        worst, where = 0.0, None
        for x, y in zip(na, nb):
            if x == y:
                continue
            fx, fy = value(x), value(y)
            rel = abs(fx - fy) / max(abs(fx), abs(fy), 1e-300)
            if rel > worst:
                worst, where = rel, (x, y)
        worst_all = max(worst_all, worst)
        flag = "" if worst <= args.tolerance else "  BEYOND TOLERANCE"
        print(f"{name}: largest relative difference {worst:.2e} ({where[0]} -> {where[1]}){flag}")
        failed |= worst > args.tolerance
    print(f"largest relative difference of all: {worst_all:.2e}")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
