#!/usr/bin/python3
"""Safetensors fixtures for tests/nn/safetensors_test.cpp, written independently of our C++ code.

Debian 12 has no `safetensors` package, so this script lays the format out by hand with struct
and json, from torch tensors, the way the reference writer does (safetensors.torch.save_file):
8-byte little-endian header length N, N bytes of compact JSON with "__metadata__" first and the
tensors sorted by dtype alignment (descending) then name, padded with spaces to a multiple of 8,
then the tensors' bytes, contiguous.

  make_safetensors_fixture.py generate [--root DIR]
      writes tests/nn/fixtures/torch_written.safetensors, its expected values
      tests/nn/fixtures/torch_written.expected.txt, and the fuzz seed corpus
      tests/nn/fuzz_corpus/ (valid_*.safetensors must load, reject_*.safetensors must be refused).
  make_safetensors_fixture.py read FILE
      a small, strict pure-Python (numpy) reader: validates FILE and prints one line per tensor,
      "tensor NAME DTYPE SHAPE HEXBITS" (float32 bit patterns of the values), and one line
      "meta KEY VALUE" per metadata entry (JSON-quoted strings). The C++ tests run it on files our
      writer produced.

Run with Debian's interpreter: /usr/bin/python3 (python3-torch, python3-numpy).
"""
import argparse
import json
import os
import struct
import sys

# Element sizes and the reference's dtype order (its writer sorts by this order, descending).
DTYPE_ORDER = ["BOOL", "U8", "I8", "F8_E5M2", "F8_E4M3", "I16", "U16", "F16", "BF16", "I32",
               "U32", "F32", "F64", "I64", "U64"]
DTYPE_SIZE = {"BOOL": 1, "U8": 1, "I8": 1, "F8_E5M2": 1, "F8_E4M3": 1, "I16": 2, "U16": 2,
              "F16": 2, "BF16": 2, "I32": 4, "U32": 4, "F32": 4, "F64": 8, "I64": 8, "U64": 8}


def compact(obj):
    return json.dumps(obj, separators=(",", ":"), ensure_ascii=False)


def layout(entries, metadata, pad=True):
    """entries: list of (name, dtype, shape, raw bytes), already in file order."""
    header = {}
    if metadata is not None:
        header["__metadata__"] = metadata
    offset = 0
    for name, dtype, shape, raw in entries:
        header[name] = {"dtype": dtype, "shape": list(shape),
                        "data_offsets": [offset, offset + len(raw)]}
        offset += len(raw)
    text = compact(header).encode("utf-8")
    if pad:
        text += b" " * ((8 - len(text) % 8) % 8)
    return struct.pack("<Q", len(text)) + text + b"".join(raw for _, _, _, raw in entries)


def raw_header_file(header_text, buffer=b"", n=None):
    """A file from literal header text (for malformed inputs); n overrides the declared length."""
    data = header_text.encode("utf-8") if isinstance(header_text, str) else header_text
    return struct.pack("<Q", len(data) if n is None else n) + data + buffer


# ------------------------------------------------------------------------------ torch fixture

def torch_fixture():
    import torch

    torch.manual_seed(20240607)
    tensors = {}
    # torchvision AlexNet-style names, PyTorch memory order.
    tensors["features.0.weight"] = torch.randn(4, 3, 3, 3)
    tensors["features.0.bias"] = torch.randn(4)
    # F16 with the awkward values: signed zero, subnormals (smallest and largest), the largest
    # finite value, infinities, NaN, and ordinary values.
    half_specials = torch.tensor(
        [0.0, -0.0, 2.0 ** -24, -(2.0 ** -24), 1023 * 2.0 ** -24, 2.0 ** -14, 65504.0, -65504.0,
         float("inf"), float("-inf"), float("nan"), 1.0, -2.5, 0.333251953125, 1000.5],
        dtype=torch.float32)
    tensors["head.0.weight"] = torch.cat([half_specials, torch.randn(15) * 10]).reshape(3, 10).half()
    tensors["head.0.bias"] = (torch.randn(10) * 3).to(torch.bfloat16)
    # F64 values that need rounding to float32, including one that overflows it.
    doubles = torch.randn(5, dtype=torch.float64) * 1e3
    doubles = torch.cat([doubles, torch.tensor([1.0 / 3.0, 1e39, -1e-50, 3.4028235677973366e38],
                                               dtype=torch.float64)])
    tensors["head.1.weight"] = doubles.reshape(3, 3)
    tensors["step"] = torch.tensor(42, dtype=torch.int64)  # scalar, shape []
    tensors["empty"] = torch.zeros(0, 3)                    # zero elements, begin == end

    # BF16 rounding check: float32 sources and torch's own BF16 of them. Ties to even both ways,
    # values just either side of a tie, the largest float (rounds to inf), subnormals.
    specials = []
    for base in (0x3F800000, 0x3F810000, 0x40490FDB, 0xC2F60000, 0x00010000, 0x7F7F0000):
        for low in (0x0000, 0x7FFF, 0x8000, 0x8001, 0xFFFF):
            specials.append(base | low)
    specials += [0x7F7FFFFF, 0xFF7FFFFF, 0x00000001, 0x80008000, 0x7F800000, 0xFF800000]
    bits = torch.tensor([b - (1 << 32) if b >= 1 << 31 else b for b in specials],
                        dtype=torch.int32)
    source = torch.cat([bits.view(torch.float32), torch.randn(32)])
    tensors["roundtrip.source"] = source
    tensors["roundtrip.bf16"] = source.to(torch.bfloat16)
    return tensors


def torch_dtype_name(tensor):
    import torch
    return {torch.float32: "F32", torch.float16: "F16", torch.bfloat16: "BF16",
            torch.float64: "F64", torch.int64: "I64", torch.int32: "I32", torch.uint8: "U8"}[
        tensor.dtype]


def torch_raw(tensor):
    import torch
    t = tensor.contiguous()
    if t.dtype == torch.bfloat16:
        t = t.view(torch.int16)
    return t.numpy().tobytes()


def f32_hex(values):
    import numpy as np
    return ",".join("%08x" % v for v in np.asarray(values, dtype="<f4").view("<u4").tolist())


def write_torch_fixture(fixtures):
    import torch

    tensors = torch_fixture()
    names = sorted(tensors, key=lambda n: (-DTYPE_ORDER.index(torch_dtype_name(tensors[n])), n))
    entries = [(n, torch_dtype_name(tensors[n]), list(tensors[n].shape), torch_raw(tensors[n]))
               for n in names]
    data = layout(entries, {"format": "pt"})
    os.makedirs(fixtures, exist_ok=True)
    with open(os.path.join(fixtures, "torch_written.safetensors"), "wb") as f:
        f.write(data)

    lines = ["# Expected contents of torch_written.safetensors, from torch (float32 bit patterns",
             "# of tensor.to(torch.float32)). Generated by tools/make_safetensors_fixture.py.",
             "# tensor NAME DTYPE SHAPE(comma-separated, 'scalar' for []) VALUES('-' if not float,",
             "# 'none' if empty)", "meta \"format\" \"pt\""]
    for n in names:
        t = tensors[n]
        shape = ",".join(str(d) for d in t.shape) or "scalar"
        if not t.is_floating_point():
            values = "-"
        elif t.numel() == 0:
            values = "none"
        else:
            values = f32_hex(t.to(torch.float32).reshape(-1).numpy())
        lines.append("tensor %s %s %s %s" % (n, torch_dtype_name(t), shape, values))
    with open(os.path.join(fixtures, "torch_written.expected.txt"), "w") as f:
        f.write("\n".join(lines) + "\n")
    return len(data)


# ------------------------------------------------------------------------------- fuzz corpus

def f32_bytes(values):
    return struct.pack("<%df" % len(values), *values)


def corpus():
    """(file name, bytes): two valid files, then one file per rejection class."""
    ok = [("a", "F32", [2], f32_bytes([1.0, 2.0])), ("b", "BF16", [1, 2], b"\x80\x3f\x00\x40")]
    valid = layout(ok, {"k": "v"})
    t = '"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}'
    buf8 = f32_bytes([1.0, 2.0])

    def one(entry, buffer=buf8):
        return raw_header_file("{" + entry + "}", buffer)

    files = [
        ("valid_small", valid),
        ("valid_empty", raw_header_file("{}      ")),
        ("valid_scalar_and_empty", layout([("s", "I64", [], struct.pack("<q", 7)),
                                           ("z", "F32", [0, 4], b"")], None)),
        ("reject_short_prefix", b"\x08\x00\x00"),
        ("reject_header_too_large", struct.pack("<Q", 100_000_001) + b"{}"),
        ("reject_header_past_eof", raw_header_file("{}", n=64)),
        ("reject_header_not_utf8", raw_header_file(b'{"\xff":1}')),
        ("reject_header_not_object", raw_header_file("[1,2,3]")),
        ("reject_header_not_json", raw_header_file('{"a":{"dtype":"F32",')),
        ("reject_trailing_garbage_json", raw_header_file('{} x')),
        ("reject_duplicate_name", one(t + "," + t.replace("[0,8]", "[8,16]"), buf8 * 2)),
        ("reject_duplicate_metadata", one('"__metadata__":{"k":"1","k":"2"},' + t)),
        ("reject_metadata_twice", one('"__metadata__":{},"__metadata__":{},' + t)),
        ("reject_metadata_not_object", one('"__metadata__":["x"],' + t)),
        ("reject_metadata_value_not_string", one('"__metadata__":{"k":1},' + t)),
        ("reject_entry_not_object", one('"a":[0,8]')),
        ("reject_unknown_field", one(t[:-1] + ',"extra":1}')),
        ("reject_repeated_field", one(t[:-1] + ',"dtype":"F32"}')),
        ("reject_missing_field", one('"a":{"dtype":"F32","data_offsets":[0,8]}')),
        ("reject_dtype_not_string", one(t.replace('"F32"', "4"))),
        ("reject_unknown_dtype", one(t.replace("F32", "F31"))),
        ("reject_shape_not_array", one(t.replace("[2]", "2"))),
        ("reject_shape_negative", one(t.replace("[2]", "[-2]"))),
        ("reject_shape_float", one(t.replace("[2]", "[2.0]"))),
        ("reject_shape_huge_integer", one(t.replace("[2]", "[18446744073709551616]"))),
        ("reject_offsets_not_array", one(t.replace("[0,8]", '"0-8"'))),
        ("reject_offsets_length", one(t.replace("[0,8]", "[0,8,8]"))),
        ("reject_offsets_negative", one(t.replace("[0,8]", "[-1,8]"))),
        ("reject_offsets_reversed", one(t.replace("[0,8]", "[8,0]"))),
        ("reject_shape_overflow_count", one(t.replace("[2]", "[4611686018427387904,8]"))),
        ("reject_shape_overflow_bytes", one(t.replace("[2]", "[4611686018427387904]"))),
        ("reject_size_mismatch", one(t.replace("[2]", "[3]"))),
        ("reject_offsets_out_of_range", one(t.replace("[0,8]", "[0,12]").replace("[2]", "[3]"))),
        ("reject_truncated_buffer", valid[:-3]),
        ("reject_overlap", one(t + ',"b":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}')),
        ("reject_hole", one(t.replace("[0,8]", "[4,12]"), buf8 + b"\0\0\0\0")),
        ("reject_trailing_bytes", one(t, buf8 + b"\0\0\0\0")),
    ]
    return files


def write_corpus(folder):
    os.makedirs(folder, exist_ok=True)
    for old in os.listdir(folder):
        if old.endswith(".safetensors"):
            os.remove(os.path.join(folder, old))
    for name, data in corpus():
        with open(os.path.join(folder, name + ".safetensors"), "wb") as f:
            f.write(data)
    return len(corpus())


# ------------------------------------------------------------------------------------ reader

class FormatError(Exception):
    pass


def no_duplicates(pairs):
    seen = {}
    for key, value in pairs:
        if key in seen:
            raise FormatError("duplicate key %r" % key)
        seen[key] = value
    return seen


def crc32c(data, crc=0):
    """CRC-32C (Castagnoli, reflected), bit by bit: an independent check of seegrasp's."""
    crc ^= 0xFFFFFFFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = (crc >> 1) ^ 0x82F63B78 if crc & 1 else crc >> 1
    return crc ^ 0xFFFFFFFF


def read(path):
    import numpy as np

    with open(path, "rb") as f:
        data = f.read()
    if len(data) < 8:
        raise FormatError("shorter than the 8-byte prefix")
    (n,) = struct.unpack("<Q", data[:8])
    if n > 100_000_000 or 8 + n > len(data):
        raise FormatError("bad header length %d" % n)
    if n % 8 != 0:
        raise FormatError("header length %d is not padded to a multiple of 8" % n)
    text = data[8:8 + n].decode("utf-8")
    if not text.startswith("{") or text.rstrip(" ") != text.rstrip():
        raise FormatError("header must start with '{' and be padded with spaces only")
    header = json.loads(text, object_pairs_hook=no_duplicates)
    buffer = data[8 + n:]
    metadata = header.pop("__metadata__", {})
    if not all(isinstance(k, str) and isinstance(v, str) for k, v in metadata.items()):
        raise FormatError("metadata must map strings to strings")
    # seegrasp's writer records each tensor's CRC-32C; when present it must match every tensor.
    checksums = json.loads(metadata.pop("seegrasp.crc32c", "null"))
    lines = ["meta %s %s" % (json.dumps(k, ensure_ascii=False), json.dumps(v, ensure_ascii=False))
             for k, v in sorted(metadata.items())]
    end = 0
    for name, info in sorted(header.items(), key=lambda item: item[1]["data_offsets"]):
        if set(info) != {"dtype", "shape", "data_offsets"}:
            raise FormatError("tensor %r: fields %s" % (name, sorted(info)))
        begin, stop = info["data_offsets"]
        count = 1
        for d in info["shape"]:
            count *= d
        if begin != end or stop - begin != count * DTYPE_SIZE[info["dtype"]]:
            raise FormatError("tensor %r: bad data_offsets %r" % (name, info["data_offsets"]))
        end = stop
        raw = buffer[begin:stop]
        if checksums is not None:
            if checksums.get(name) != "%08x" % crc32c(raw):
                raise FormatError("tensor %r: CRC-32C %08x, the file records %r"
                                  % (name, crc32c(raw), checksums.get(name)))
        dtype = info["dtype"]
        if dtype == "F32":
            values = np.frombuffer(raw, dtype="<f4")
        elif dtype == "BF16":
            values = (np.frombuffer(raw, dtype="<u2").astype("<u4") << 16).view("<f4")
        elif dtype == "F16":
            values = np.frombuffer(raw, dtype="<f2").astype("<f4")
        elif dtype == "F64":
            with np.errstate(over="ignore"):  # beyond float32's range -> inf, as intended
                values = np.frombuffer(raw, dtype="<f8").astype("<f4")
        else:
            values = None
        shape = ",".join(str(d) for d in info["shape"]) or "scalar"
        hexbits = "-" if values is None else (f32_hex(values) if len(values) else "none")
        lines.append("tensor %s %s %s %s" % (name, dtype, shape, hexbits))
    if end != len(buffer):
        raise FormatError("buffer has %d bytes, tensors cover %d" % (len(buffer), end))
    if checksums is not None:
        lines.append("checksums verified %d" % len(checksums))
    return lines


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    gen = sub.add_parser("generate", help="write the fixtures and the fuzz corpus")
    gen.add_argument("--root", default=os.path.join(os.path.dirname(__file__), ".."),
                     help="repository root (default: this script's parent folder)")
    rd = sub.add_parser("read", help="validate a file and print its tensors")
    rd.add_argument("file")
    args = parser.parse_args()
    if args.command == "generate":
        size = write_torch_fixture(os.path.join(args.root, "tests", "nn", "fixtures"))
        count = write_corpus(os.path.join(args.root, "tests", "nn", "fuzz_corpus"))
        print("torch_written.safetensors: %d bytes; fuzz corpus: %d files" % (size, count))
        return 0
    try:
        print("\n".join(read(args.file)))
    except (FormatError, ValueError, KeyError, TypeError) as error:
        print("%s: %s" % (args.file, error), file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
