#!/usr/bin/python3
"""Independent float64 NumPy reference of the π0.5 action expert with the paper's spatial injection.

Written from openpi's semantics (src/openpi/models/pi0.py, gemma.py, models_pytorch/pi0_pytorch.py and
its modified modeling_gemma.py; see models/README.md), sharing no code with pointact's runtime. Reads a
π0.5 checkpoint folder (openpi or LeRobot names, F32 or BF16) and an inputs file; computes one action
chunk (normalised actions, [horizon, action_dim]) by openpi's sample_actions with the prefix KV cache.

  reference_pi05.py make-inputs --checkpoint DIR --out IN.safetensors [--prefix-tokens P] [--seed S]
                                [--kv-dtype f32|bf16] [--displacement X Y Z]
  reference_pi05.py compare --checkpoint DIR --inputs IN.safetensors --actual OUT.safetensors
                            [--tolerance 1e-4] [--no-spatial] [--injection adarms_cond|time_mlp_input]

Inputs tensors: prefix_k, prefix_v [depth, P, kv_heads * head_dim] F32 or BF16 (post-RoPE, as the
backbone's cache holds them), prefix_valid [P] I8, noise [H, A] F32, displacement [3] F32 (optional).
"""
import argparse
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from reference_head import read_safetensors  # noqa: E402  (the test folder's plain safetensors reader)

VARIANTS = {"gemma_300m": (8, 1, 256), "gemma_300m_lora": (8, 1, 256), "dummy": (8, 1, 16)}
EXPERT = "paligemma_with_expert.gemma_expert.model."


def load(ck_dir):
    t = read_safetensors(os.path.join(ck_dir, "model.safetensors"))
    root = "model." if "model." + EXPERT + "layers.0.self_attn.q_proj.weight" in t else ""
    with open(os.path.join(ck_dir, "config.json")) as f:
        cfg = json.load(f)
    heads, kv, hd = VARIANTS[cfg["action_expert_variant"]]
    horizon = cfg.get("chunk_size", cfg.get("action_horizon"))
    steps = cfg.get("num_inference_steps", 10)
    depth = 0
    while root + EXPERT + "layers.%d.self_attn.q_proj.weight" % depth in t:
        depth += 1
    return dict(t=t, root=root, heads=heads, kv=kv, hd=hd, horizon=horizon, steps=steps, depth=depth,
                min_period=cfg.get("min_period", 4e-3), max_period=cfg.get("max_period", 4.0))


def write_safetensors(path, tensors):
    import struct
    header, blobs, off = {}, [], 0
    for name, (dtype, a) in tensors.items():
        if dtype == "BF16":
            u = a.astype(np.float32).view(np.uint32)
            raw = ((u + 0x7FFF + ((u >> 16) & 1)) >> 16).astype("<u2").tobytes()
        else:
            raw = a.astype("<f4" if dtype == "F32" else "i1").tobytes()
        header[name] = {"dtype": dtype, "shape": list(a.shape), "data_offsets": [off, off + len(raw)]}
        blobs.append(raw)
        off += len(raw)
    h = json.dumps(header).encode()
    h += b" " * ((8 - (8 + len(h)) % 8) % 8)
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(h)) + h + b"".join(blobs))


def silu(x):
    return x / (1.0 + np.exp(-x))


def gelu_tanh(x):
    return 0.5 * x * (1.0 + np.tanh(math.sqrt(2.0 / math.pi) * (x + 0.044715 * x ** 3)))


def posemb_sincos(t, dim, min_period, max_period):
    fraction = np.linspace(0.0, 1.0, dim // 2)
    period = min_period * (max_period / min_period) ** fraction
    arg = t * (1.0 / period) * 2.0 * math.pi
    return np.concatenate([np.sin(arg), np.cos(arg)])


def rope(x, pos, hd):
    """x [rows, heads, hd] at positions pos [rows]: half-split rotation, wavelength 10000."""
    half = hd // 2
    timescale = 10000.0 ** ((2.0 / hd) * np.arange(half))
    rad = pos[:, None, None] / timescale[None, None, :]
    c, s = np.cos(rad), np.sin(rad)
    x1, x2 = x[..., :half], x[..., half:]
    return np.concatenate([x1 * c - x2 * s, x2 * c + x1 * s], axis=-1)


def ada_rms(x, cond, wt, b):
    """Gemma RMSNorm (eps 1e-6) with the adaptive modulation: returns (normed, gate)."""
    mod = cond @ wt.T + b
    scale, shift, gate = np.split(mod, 3)
    normed = x / np.sqrt(np.mean(x * x, axis=-1, keepdims=True) + 1e-6)
    return normed * (1.0 + scale) + shift, gate


def chunk(m, inputs, spatial=True, injection="adarms_cond"):
    t, r = m["t"], m["root"]
    E = r + EXPERT
    L = lambda name, x: x @ t[r + name + ".weight"].T + t[r + name + ".bias"]  # noqa: E731
    kp, vp = inputs["prefix_k"], inputs["prefix_v"]  # [depth, P, kv*hd]
    valid = inputs["prefix_valid"] != 0
    P = kp.shape[1]
    H, heads, kv, hd, steps = m["horizon"], m["heads"], m["kv"], m["hd"], m["steps"]
    group = heads // kv
    width = t[r + "action_in_proj.weight"].shape[0]
    z_sp = np.zeros(width)
    if spatial and "displacement" in inputs and (r + "spatial_mlp.fc1.weight") in t:
        h = np.maximum(L("spatial_mlp.fc1", inputs["displacement"]), 0.0)
        z_sp = L("spatial_mlp.fc2", h)
    # Suffix positions: number of valid prefix tokens + index; the actions attend to every valid prefix
    # token and to each other (bidirectionally).
    pos = valid.sum() + np.arange(H)
    key_ok = np.concatenate([valid, np.ones(H, bool)])
    x = inputs["noise"].copy()
    dt = -1.0 / steps
    for s in range(steps):
        time = 1.0 + s * dt
        emb = posemb_sincos(time, width, m["min_period"], m["max_period"])
        if injection == "time_mlp_input":
            emb = emb + z_sp
        cond = silu(L("time_mlp_out", silu(L("time_mlp_in", emb))))
        if injection == "adarms_cond":
            cond = cond + z_sp
        hcur = L("action_in_proj", x)  # [H, width]
        for li in range(m["depth"]):
            lp = E + "layers.%d." % li
            n, g1 = ada_rms(hcur, cond, t[lp + "input_layernorm.dense.weight"], t[lp + "input_layernorm.dense.bias"])
            q = (n @ t[lp + "self_attn.q_proj.weight"].T).reshape(H, heads, hd)
            k = (n @ t[lp + "self_attn.k_proj.weight"].T).reshape(H, kv, hd)
            v = (n @ t[lp + "self_attn.v_proj.weight"].T).reshape(H, kv, hd)
            q, k = rope(q, pos, hd), rope(k, pos, hd)
            K = np.concatenate([kp[li].reshape(P, kv, hd), k], axis=0)  # [P+H, kv, hd]
            V = np.concatenate([vp[li].reshape(P, kv, hd), v], axis=0)
            out = np.zeros((H, heads, hd))
            for hh in range(heads):
                g = hh // group
                logits = q[:, hh, :] @ K[:, g, :].T * hd ** -0.5  # [H, P+H]
                logits = np.where(key_ok[None, :], logits, -np.inf)
                logits -= logits.max(axis=1, keepdims=True)
                p = np.exp(logits)
                p /= p.sum(axis=1, keepdims=True)
                out[:, hh, :] = p @ V[:, g, :]
            att = out.reshape(H, heads * hd) @ t[lp + "self_attn.o_proj.weight"].T
            hcur = hcur + att * g1
            n, g2 = ada_rms(hcur, cond, t[lp + "post_attention_layernorm.dense.weight"],
                            t[lp + "post_attention_layernorm.dense.bias"])
            ff = gelu_tanh(n @ t[lp + "mlp.gate_proj.weight"].T) * (n @ t[lp + "mlp.up_proj.weight"].T)
            hcur = hcur + (ff @ t[lp + "mlp.down_proj.weight"].T) * g2
        n, _ = ada_rms(hcur, cond, t[E + "norm.dense.weight"], t[E + "norm.dense.bias"])
        v_t = L("action_out_proj", n)
        x = x + dt * v_t
    return x


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    mk = sub.add_parser("make-inputs")
    mk.add_argument("--checkpoint", required=True)
    mk.add_argument("--out", required=True)
    mk.add_argument("--prefix-tokens", type=int, default=40)
    mk.add_argument("--seed", type=int, default=7)
    mk.add_argument("--kv-dtype", choices=["f32", "bf16"], default="f32")
    mk.add_argument("--displacement", type=float, nargs=3, default=None)
    cp = sub.add_parser("compare")
    cp.add_argument("--checkpoint", required=True)
    cp.add_argument("--inputs", required=True)
    cp.add_argument("--actual", required=True)
    cp.add_argument("--tolerance", type=float, default=1e-4)
    cp.add_argument("--no-spatial", action="store_true")
    cp.add_argument("--injection", choices=["adarms_cond", "time_mlp_input"], default="adarms_cond")
    a = ap.parse_args()
    m = load(a.checkpoint)
    if a.cmd == "make-inputs":
        rng = np.random.default_rng(a.seed)
        kvw = m["kv"] * m["hd"]
        P = a.prefix_tokens
        # Padding as a tokenised prompt has it: the last few rows (and one in the middle) are not attended.
        valid = np.ones(P, np.int8)
        valid[P - max(1, P // 8):] = 0
        valid[P // 2] = 0
        a_dim = m["t"][m["root"] + "action_in_proj.weight"].shape[1]
        d = a.displacement if a.displacement is not None else list(0.3 * rng.standard_normal(3))
        kd = "BF16" if a.kv_dtype == "bf16" else "F32"
        pk = rng.standard_normal((m["depth"], P, kvw)).astype(np.float32)
        pv = rng.standard_normal((m["depth"], P, kvw)).astype(np.float32)
        write_safetensors(a.out, {
            "prefix_k": (kd, pk), "prefix_v": (kd, pv), "prefix_valid": ("I8", valid),
            "noise": ("F32", rng.standard_normal((m["horizon"], a_dim)).astype(np.float32)),
            "displacement": ("F32", np.array(d, np.float32))})
        print("wrote %s: prefix %d tokens (%d valid), %s K/V" % (a.out, P, int(valid.sum()), kd))
        return 0
    inputs = read_safetensors(a.inputs)
    want = chunk(m, inputs, spatial=not a.no_spatial, injection=a.injection)
    got = read_safetensors(a.actual)["action_chunk"]
    if got.shape != want.shape:
        print("shape %s, expected %s" % (got.shape, want.shape))
        return 1
    err = np.linalg.norm(got - want) / max(np.linalg.norm(want), 1e-30)
    print("relative Frobenius error %.3g (tolerance %.3g), chunk norm %.4g" % (err, a.tolerance,
                                                                               np.linalg.norm(want)))
    return 0 if err <= a.tolerance else 1


if __name__ == "__main__":
    sys.exit(main())
