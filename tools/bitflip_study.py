#!/usr/bin/python3
"""Single-bit flips in a dataset: which does `seegrasp inspect` refuse, which change the data?

    /usr/bin/python3 tools/bitflip_study.py D.h5 [--flips 200] [--seed 1] [--seegrasp build/seegrasp]
    /usr/bin/python3 tools/bitflip_study.py D.h5 --without-checksums OLD.h5   # also OLD.h5 first

For each flip: a copy of the file with one bit flipped (byte uniform in [--from, end of file),
bit uniform), `seegrasp inspect` on it (exit code; a signal is a failure of ours), and h5py's
reading of everything in it (every dataset and attribute) compared with the undamaged file's.
A flip "changes the data" when h5py reads back something different or cannot read it. The goal:
inspect refuses every flip that changes the data, and never dies of a signal.

--without-checksums OLD.h5 first rewrites D.h5 with h5py in the layout of files without checksums
(images chunked with deflate only, labels and states contiguous, the HDF5 format h5py writes by
default), then studies both files with the same flips. Needs Debian's python3-h5py.
"""
import argparse
import hashlib
import os
import random
import shutil
import subprocess
import sys
import tempfile

import h5py
import numpy as np


def fingerprint(path):
    """A digest of everything h5py reads from the file, or None if it cannot read it all. In a
    child process: libhdf5 can crash on a damaged file, in h5py as anywhere."""
    run = subprocess.run([sys.executable, os.path.abspath(__file__), "--fingerprint", path],
                         stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, timeout=600)
    text = run.stdout.decode().strip()
    return text if run.returncode == 0 and text else None


def fingerprint_here(path):
    digest = hashlib.sha256()
    try:
        with h5py.File(path, "r") as f:
            def visit(name, obj):
                digest.update(name.encode())
                for key in sorted(obj.attrs):
                    digest.update(key.encode())
                    digest.update(np.asarray(obj.attrs[key]).tobytes())
                if isinstance(obj, h5py.Dataset):
                    digest.update(np.ascontiguousarray(obj[()]).tobytes())
            for key in sorted(f.attrs):
                digest.update(np.asarray(f.attrs[key]).tobytes())
            f.visititems(visit)
    except Exception:  # any failure to read counts as "cannot read it"
        return None
    return digest.hexdigest()


def strip_checksums(src, dst):
    """Rewrites `src` as a file without checksums: the layout seegrasp wrote before them."""
    with h5py.File(src, "r") as f, h5py.File(dst, "w") as g:
        def copy_attrs(a, b):
            for key, value in a.attrs.items():
                b.attrs[key] = value

        def visit(name, obj):
            if isinstance(obj, h5py.Group):
                copy_attrs(obj, g.require_group(name))
                return
            data = obj[()]
            if name.endswith("current_image") or name.endswith("target_image"):
                chunks = ((1,) + data.shape[1:]) if name.endswith("current_image") else data.shape
                ds = g.create_dataset(name, data=data, chunks=chunks, compression="gzip",
                                      compression_opts=1)
            else:
                ds = g.create_dataset(name, data=data)
            copy_attrs(obj, ds)
        f.visititems(visit)


def study(path, flips, seegrasp, start, rng_seed, workdir):
    clean = fingerprint(path)
    if clean is None:
        sys.exit("bitflip_study: h5py cannot read the undamaged file %s" % path)
    data = open(path, "rb").read()
    rng = random.Random(rng_seed)
    damaged = os.path.join(workdir, "flipped.h5")
    counts = {"refused": 0, "ok": 0, "signal": 0, "changed": 0, "refused_changed": 0,
              "ok_changed": 0}
    exit_codes = {}
    for _ in range(flips):
        byte = rng.randrange(min(start, len(data) - 1), len(data))
        bit = rng.randrange(8)
        copy = bytearray(data)
        copy[byte] ^= 1 << bit
        with open(damaged, "wb") as out:
            out.write(copy)
        run = subprocess.run([seegrasp, "inspect", damaged], stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL, timeout=600)
        exit_codes[run.returncode] = exit_codes.get(run.returncode, 0) + 1
        changed = fingerprint(damaged) != clean
        counts["changed"] += changed
        if run.returncode < 0:
            counts["signal"] += 1
            print("  signal %d at byte %d bit %d" % (-run.returncode, byte, bit))
        elif run.returncode == 0:
            counts["ok"] += 1
            counts["ok_changed"] += changed
            if changed:
                print("  passed inspect but changed the data: byte %d bit %d" % (byte, bit))
        else:
            counts["refused"] += 1
            counts["refused_changed"] += changed
    print("%s (%d bytes): %d flips from byte %d, seed %d" % (path, len(data), flips, start,
                                                           rng_seed))
    print("  inspect: %d refused, %d OK, %d signals; exit codes %s" % (
        counts["refused"], counts["ok"], counts["signal"],
        ", ".join("%d: %d" % kv for kv in sorted(exit_codes.items()))))
    print("  changed the data (h5py reads something else or cannot read it): %d; of those "
          "refused by inspect: %d; passed inspect: %d" % (
              counts["changed"], counts["refused_changed"], counts["ok_changed"]))
    return counts


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "--fingerprint":
        digest = fingerprint_here(sys.argv[2])
        if digest is not None:
            print(digest)
        sys.exit(0 if digest is not None else 1)
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("dataset")
    parser.add_argument("--flips", type=int, default=200)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--from", dest="start", type=int, default=0,
                        help="first byte that may be flipped (default 0)")
    parser.add_argument("--seegrasp", default="build/seegrasp")
    parser.add_argument("--without-checksums", metavar="OLD.h5",
                        help="also study a copy rewritten without checksums, written here")
    args = parser.parse_args()
    workdir = tempfile.mkdtemp(prefix="bitflip-")
    try:
        failed = False
        if args.without_checksums:
            strip_checksums(args.dataset, args.without_checksums)
            old = study(args.without_checksums, args.flips, args.seegrasp, args.start, args.seed,
                        workdir)
            failed |= old["signal"] > 0
        new = study(args.dataset, args.flips, args.seegrasp, args.start, args.seed, workdir)
        failed |= new["signal"] > 0 or new["ok_changed"] > 0
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
