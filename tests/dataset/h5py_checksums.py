"""Opens a seegrasp dataset with h5py and prints what a Python user sees, as JSON: every dataset's
dtype, shape and CRC-32 of its bytes, and the attributes. dataset_layout_test compares this with
what it wrote. Run with Debian's interpreter: /usr/bin/python3 h5py_checksums.py D.h5"""
import json
import sys
import zlib

import h5py
import numpy as np


def describe(ds):
    array = ds[()]
    return {"dtype": str(array.dtype), "shape": list(array.shape),
            "crc32": zlib.crc32(np.ascontiguousarray(array).tobytes())}


def main(path):
    out = {"datasets": {}, "attrs": {}, "masks": {}}
    with h5py.File(path, "r") as f:
        data = f["data"]
        # Strings are fixed-length: h5py gives numpy.bytes_, decoded here as a user would.
        out["attrs"] = {
            "format": data.attrs["format"].decode("utf-8"),
            "version": int(data.attrs["version"]),
            "total": int(data.attrs["total"]),
            "env_args": data.attrs["env_args"].decode("utf-8"),
            "env_args_seed": json.loads(data.attrs["env_args"])["seed"],
            "action_names": [s.decode("utf-8") for s in data.attrs["action_names"]],
            "action_min": [float(v) for v in data.attrs["action_min"]],
            "action_max": [float(v) for v in data.attrs["action_max"]],
        }
        for name, demo in data.items():
            out["attrs"][name] = {"num_samples": int(demo.attrs["num_samples"]),
                                  "ball_radius": float(demo.attrs["ball_radius"])}

            def visit(rel, obj, name=name):
                if isinstance(obj, h5py.Dataset):
                    out["datasets"]["data/%s/%s" % (name, rel)] = describe(obj)
            demo.visititems(visit)
        for split in f["mask"]:
            # robomimic's way of reading a mask.
            out["masks"][split] = [e.decode("utf-8") for e in np.array(f["mask/" + split][:])]
    json.dump(out, sys.stdout, sort_keys=True)


if __name__ == "__main__":
    main(sys.argv[1])
