"""What the PyTorch peers of `pointact-bench head` share (bench/peer/*_torch.py): a safetensors reader
without the safetensors package, the nearest-rank percentile pointact-bench uses, and every way this
PyTorch build can run a model (fp32 eager and TorchScript, dynamic int8 on every quantised engine, eager
and TorchScript), so that each peer runs at its best.
"""
import copy
import json
import math
import os
import struct

import numpy as np
import torch
from torch import nn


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
        np_dtype = {"F32": "<f4", "BF16": "<u2", "I8": "i1"}[t["dtype"]]
        count = (e - b) // np.dtype(np_dtype).itemsize
        raw = np.memmap(path, dtype=np_dtype, mode="r", offset=base + b, shape=(count,)) if count else np.zeros(0, np_dtype)
        out[name] = (t["dtype"], t["shape"], raw)
    return out


def as_f32(entry, index=None):
    """fp32 copy of a tensor (or of its slice `index` along dim 0); BF16 widened exactly."""
    dtype, shape, raw = entry
    a = raw.reshape(shape)
    if index is not None:
        a = a[index]
    a = np.array(a)
    if dtype == "BF16":
        a = (a.astype(np.uint32) << 16).view(np.float32)
    return torch.from_numpy(a.astype(np.float32, copy=False))


def percentile(v, p):  # nearest rank, as pointact-bench
    v = sorted(v)
    return v[min(len(v), max(1, math.ceil(p * len(v)))) - 1]


def jit_frozen(model, inputs, order):
    """TorchScript: traced with these inputs, frozen (weights folded in as constants) and optimised for
    inference, the fastest TorchScript path torch 1.13 offers on the CPU. (model, None) or (None, why)."""
    try:
        with torch.no_grad():
            traced = torch.jit.trace(model, tuple(inputs[k] for k in order), check_trace=False)
            return torch.jit.optimize_for_inference(torch.jit.freeze(traced.eval())), None
    except Exception as e:  # a peer setting that does not work here is reported, not fatal
        return None, "%s: %s" % (type(e).__name__, str(e).splitlines()[0] if str(e) else "")


def configurations(model, inputs, order, precisions, engines, jit, fp32_jit):
    """Every way this PyTorch build can run the head: (name, engine or None, callable or None, why not)."""
    # fp32 runs on OpenBLAS, whose kernels follow OPENBLAS_CORETYPE (bench/compare.sh runs the peer with
    # it as the environment sets it and unset, OpenBLAS's own choice): named so that both can be told apart.
    blas = "OpenBLAS %s" % os.environ.get("OPENBLAS_CORETYPE", "autodetected core")
    for prec in precisions:
        if prec == "fp32":
            yield "fp32-eager (%s)" % blas, None, model, None
            if fp32_jit:
                m, why = jit_frozen(model, inputs, order)
                yield "fp32-jit-frozen (%s)" % blas, None, m, why
                m = None  # freed before the next copy of the model is made
            continue
        if not engines:
            yield "int8-dynamic", None, None, "no quantised engine in this build"
        for engine in engines:
            # The engine packs the weights when quantising and runs them: set for both.
            torch.backends.quantized.engine = engine
            try:
                # A copy: the fp32 model stays the reference whatever the order of --precision.
                q = torch.ao.quantization.quantize_dynamic(copy.deepcopy(model), {nn.Linear}, dtype=torch.qint8)
                why = None
            except Exception as e:
                q, why = None, "%s: %s" % (type(e).__name__, str(e).splitlines()[0] if str(e) else "")
            yield "int8-dynamic (%s)" % engine, engine, q, why
            if jit and q is not None:
                m, why = jit_frozen(q, inputs, order)
                yield "int8-dynamic (%s) jit-frozen" % engine, engine, m, why
                m = None
            q = None
