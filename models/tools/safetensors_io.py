"""safetensors files for pointact's Python tools (fixtures, the trainer, the benchmark peers), without the
safetensors package: a memory-mapped reader and a writer (F32 or BF16 floats, I8, I32). The test references in
tests/models keep their own, on purpose: they share no code with what they check.
"""
import json
import struct

import numpy as np


def open_safetensors(path):
    """name → (dtype, shape, numpy memmap view), without the safetensors package."""
    with open(path, "rb") as f:
        n = struct.unpack("<Q", f.read(8))[0]
        header = json.loads(f.read(n))
    base = 8 + n
    out = {}
    for name, t in header.items():
        if name == "__metadata__":
            continue
        b, e = t["data_offsets"]
        np_dtype = {"F32": "<f4", "BF16": "<u2", "F16": "<f2", "I8": "i1", "I32": "<i4"}[t["dtype"]]
        count = (e - b) // np.dtype(np_dtype).itemsize
        raw = np.memmap(path, dtype=np_dtype, mode="r", offset=base + b, shape=(count,)) if count else np.zeros(0, np_dtype)
        out[name] = (t["dtype"], t["shape"], raw)
    return out


def to_bf16_bytes(a):
    """fp32 → bf16, round to nearest even (the weights' on-disk dtype in released checkpoints)."""
    u = a.astype(np.float32).view(np.uint32)
    rounded = ((u + 0x7FFF + ((u >> 16) & 1)) >> 16).astype(np.uint16)
    return rounded.tobytes()


def write_safetensors(path, items, dtype):
    """`items`: (name, array). Float arrays are written as `dtype` ("f32" or "bf16"), int8 / int32 arrays as
    I8 / I32; wider elements first, so every tensor is aligned to its element size."""
    def encode(a):
        if a.dtype == np.int8:
            return "I8", a.tobytes()
        if a.dtype == np.int32:
            return "I32", a.astype("<i4").tobytes()
        if not np.issubdtype(a.dtype, np.floating):
            raise ValueError("safetensors_io: %s has dtype %s (write float, int8 or int32)" % (name_of[id(a)], a.dtype))
        if dtype == "bf16":
            return "BF16", to_bf16_bytes(a)
        return "F32", a.astype("<f4").tobytes()

    arrays = [(name, np.asarray(a)) for name, a in items]
    name_of = {id(a): name for name, a in arrays}
    encoded = [(name, a.shape) + encode(a) for name, a in arrays]
    width = {"F32": 4, "I32": 4, "BF16": 2, "I8": 1}
    encoded.sort(key=lambda e: -width[e[2]])  # stable: same-width tensors keep their order
    header, blobs, offset = {}, [], 0
    for name, shape, dt, raw in encoded:
        header[name] = {"dtype": dt, "shape": list(shape), "data_offsets": [offset, offset + len(raw)]}
        blobs.append(raw)
        offset += len(raw)
    header["__metadata__"] = {"format": "pt"}
    h = json.dumps(header, separators=(",", ":")).encode()
    h += b" " * ((8 - (8 + len(h)) % 8) % 8)
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(h)))
        f.write(h)
        for b in blobs:
            f.write(b)
