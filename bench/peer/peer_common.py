"""What the PyTorch peers of `pointact-bench head` share (bench/peer/*_torch.py): a safetensors reader
without the safetensors package, the nearest-rank percentile pointact-bench uses, and every way this
PyTorch build can run a model (fp32 eager and TorchScript, dynamic int8 on every quantised engine, eager
and TorchScript), so that each peer runs at its best.
"""
import copy
import json
import math
import os
import sys
import time

import numpy as np
import torch
from torch import nn

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "models", "tools"))
from safetensors_io import open_safetensors  # noqa: E402,F401  (re-exported for the peers)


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


def run_all(model, inputs, order, io, precisions, engines, jit, fp32_jit, threads, warmup, chunks, load_s):
    """Times `model` in every configuration (configurations()) on every thread count and returns the rows
    of the peer's report; each chunk is compared with pointact's own chunks in `io` (pointact-hH-PREC)."""
    H = model.horizon
    rows = []
    pointact = {}
    for prec in ("fp32", "int8"):
        p = os.path.join(io, "pointact-h%d-%s.safetensors" % (H, prec))
        if os.path.exists(p):
            t = open_safetensors(p)["action_chunk"]
            pointact[prec] = torch.from_numpy(np.array(t[2]).reshape(t[1]).astype(np.float32))
    reference = None
    for name, engine, run, why in configurations(model, inputs, order, precisions, engines, jit, fp32_jit):
        if run is None:
            print("peer: H %d, %s: not run (%s)" % (H, name, why), file=sys.stderr, flush=True)
            rows.append(dict(horizon=H, precision=name, skipped=why))
            continue
        if engine is not None:
            torch.backends.quantized.engine = engine
        # TorchScript's profiling executor optimises the graph on the second call: one more warm-up.
        extra = 1 if "jit" in name else 0
        for t in threads:
            torch.set_num_threads(t)
            ms, out = [], None
            try:
                with torch.no_grad():
                    for i in range(warmup + extra + chunks):
                        c0 = time.perf_counter()
                        out = run(*(inputs[k] for k in order))
                        if i >= warmup + extra:
                            ms.append(1e3 * (time.perf_counter() - c0))
            except Exception as e:  # one configuration failing does not end the comparison
                why = "%s: %s" % (type(e).__name__, str(e).splitlines()[0] if str(e) else "")
                print("peer: H %d, %s, %d thread(s): failed (%s)" % (H, name, t, why), file=sys.stderr, flush=True)
                rows.append(dict(horizon=H, precision=name, threads=t, skipped=why))
                continue
            row = dict(horizon=H, precision=name, engine=engine, threads=t, chunks=len(ms),
                       p50_ms=percentile(ms, 0.5), p90_ms=percentile(ms, 0.9), p99_ms=percentile(ms, 0.99),
                       min_ms=min(ms), max_ms=max(ms), load_s=load_s)
            if name.startswith("fp32-eager") and reference is None:
                reference = out
            # Same weights and inputs: the chunks must agree (pointact int8 vs PyTorch fp32 within int8 error).
            for pp, chunk in pointact.items():
                row["rel_error_pointact_%s_vs_this" % pp] = float(torch.linalg.norm(chunk - out) / torch.linalg.norm(out))
                if reference is not None and reference is not out:
                    row["rel_error_pointact_%s_vs_torch_fp32" % pp] = float(
                        torch.linalg.norm(chunk - reference) / torch.linalg.norm(reference))
            if reference is not None and reference is not out:
                row["rel_error_vs_torch_fp32_eager"] = float(
                    torch.linalg.norm(out - reference) / torch.linalg.norm(reference))
            print("peer: H %d, %s, %d thread(s): p50 %.1f ms (min %.1f, max %.1f; %d chunks)%s" % (
                H, name, t, row["p50_ms"], row["min_ms"], row["max_ms"], len(ms),
                "".join(", rel. error vs pointact %s %.2e" % (k.split("_")[3], v)
                        for k, v in row.items() if k.startswith("rel_error_pointact") and k.endswith("vs_this"))),
                file=sys.stderr, flush=True)
            rows.append(row)
        run = None
    return rows
