"""Single-bit flips in a dataset file: which of them change the data, and which of those
`seegrasp inspect` detects (docs/dataset.md, "Checksums").

  /usr/bin/python3 tools/bitflip_experiment.py build/seegrasp D.h5 [--flips 200] [--seed 1]

Each flip is one random bit at a uniformly random byte from the first byte of dataset data to the
end of the file (past the superblock and the first object headers, where a flip would only make
the file unopenable). A flip "changes the data" when h5py, reading every attribute and every
dataset of the flipped copy, gets something different from the original or an error (h5py
verifies HDF5's checksums too). It is "detected" when `seegrasp inspect` exits non-zero. Prints
the counts and the flips that changed the data undetected."""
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


def readout(path):
    """A digest of everything h5py reads from `path`, or the text of its error."""
    digest = hashlib.sha256()
    try:
        with h5py.File(path, "r") as f:
            def visit(name, obj):
                digest.update(name.encode())
                for key in sorted(obj.attrs.keys()):
                    digest.update(key.encode())
                    digest.update(repr(obj.attrs[key]).encode())
                if isinstance(obj, h5py.Dataset):
                    digest.update(np.ascontiguousarray(obj[()]).tobytes())
            for key in sorted(f.attrs.keys()):
                digest.update(repr(f.attrs[key]).encode())
            f.visititems(visit)
    except Exception as e:  # any failure to read is a change a reader meets
        return "error: %s" % e
    return digest.hexdigest()


def first_data_byte(path):
    first = os.path.getsize(path)
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            nonlocal first
            if isinstance(obj, h5py.Dataset) and obj.size > 0:
                if obj.chunks is None:
                    first = min(first, obj.id.get_offset() or first)
                else:
                    for i in range(obj.id.get_num_chunks()):
                        first = min(first, obj.id.get_chunk_info(i).byte_offset)
        f.visititems(visit)
    return first


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("seegrasp")
    p.add_argument("dataset")
    p.add_argument("--flips", type=int, default=200)
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    rng = random.Random(a.seed)
    original = readout(a.dataset)
    size = os.path.getsize(a.dataset)
    start = first_data_byte(a.dataset)
    changed = detected = changed_detected = 0
    missed = []
    with tempfile.TemporaryDirectory() as tmp:
        copy = os.path.join(tmp, "flipped.h5")
        for k in range(a.flips):
            byte, bit = rng.randrange(start, size), rng.randrange(8)
            shutil.copyfile(a.dataset, copy)
            with open(copy, "r+b") as f:
                f.seek(byte)
                b = f.read(1)[0]
                f.seek(byte)
                f.write(bytes([b ^ (1 << bit)]))
            is_changed = readout(copy) != original
            run = subprocess.run([a.seegrasp, "inspect", copy], stdout=subprocess.DEVNULL,
                                 stderr=subprocess.DEVNULL)
            if run.returncode < 0:
                sys.exit("flip %d (byte %d bit %d): inspect died of signal %d"
                         % (k, byte, bit, -run.returncode))
            is_detected = run.returncode != 0
            changed += is_changed
            detected += is_detected
            changed_detected += is_changed and is_detected
            if is_changed and not is_detected:
                missed.append((byte, bit))
    print("%s: %d bytes, flips in bytes %d..%d" % (a.dataset, size, start, size - 1))
    print("flips %d: changed the data %d, detected by inspect %d, changed and detected %d, "
          "changed and undetected %d" % (a.flips, changed, detected, changed_detected,
                                         len(missed)))
    for byte, bit in missed[:20]:
        print("  undetected change: byte %d bit %d" % (byte, bit))


if __name__ == "__main__":
    main()
