#!/usr/bin/python3
"""Independent float64 NumPy reference of the GR00T N1.6 action head with the paper's spatial injection.

Written from shared/docs/gr00t-n1.6-action-head.md and method.md alone; shares no code with pointact's
runtime. Reads a GR00T-layout checkpoint folder (single model.safetensors, F32 or BF16) and an inputs
file, computes one action chunk (normalised actions, [horizon, action_dim]).

  reference_head.py make-inputs --checkpoint DIR --out IN.safetensors [--vl-tokens L] [--seed S]
  reference_head.py compare --checkpoint DIR --inputs IN.safetensors --embodiment ID --actual OUT.safetensors
                            [--tolerance 1e-4] [--no-spatial]

Inputs tensors: state [S] F32, vl_features [L, VL] F32, image_mask [L] I8, attention_mask [L] I8,
noise [H, A] F32, and either displacement [3] F32 or target_point + gripper_point [3] F32.
"""
import argparse
import json
import os
import struct
import sys

import numpy as np


def read_safetensors(path):
    with open(path, "rb") as f:
        raw = f.read()
    n = struct.unpack("<Q", raw[:8])[0]
    header = json.loads(raw[8:8 + n])
    data = raw[8 + n:]
    out = {}
    for name, t in header.items():
        if name == "__metadata__":
            continue
        b, e = t["data_offsets"]
        buf = data[b:e]
        if t["dtype"] == "F32":
            a = np.frombuffer(buf, "<f4")
        elif t["dtype"] == "BF16":
            a = (np.frombuffer(buf, "<u2").astype(np.uint32) << 16).view(np.float32)
        elif t["dtype"] == "I8":
            a = np.frombuffer(buf, "i1")
        else:
            raise ValueError("%s: dtype %s" % (name, t["dtype"]))
        out[name] = a.reshape(t["shape"]).astype(np.float64)
    return out


def write_safetensors(path, tensors):
    header, blobs, off = {}, [], 0
    for name, (dtype, a) in tensors.items():
        raw = a.astype("<f4" if dtype == "F32" else "i1").tobytes()
        header[name] = {"dtype": dtype, "shape": list(a.shape), "data_offsets": [off, off + len(raw)]}
        blobs.append(raw)
        off += len(raw)
    h = json.dumps(header).encode()
    h += b" " * ((8 - (8 + len(h)) % 8) % 8)
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(h)) + h + b"".join(blobs))


def layer_norm(x, w=None, b=None, eps=1e-5):
    mu = x.mean(-1, keepdims=True)
    var = ((x - mu) ** 2).mean(-1, keepdims=True)
    y = (x - mu) / np.sqrt(var + eps)
    return y * w + b if w is not None else y


def silu(x):
    return x / (1.0 + np.exp(-x))


def gelu_tanh(x):
    return 0.5 * x * (1.0 + np.tanh(np.sqrt(2.0 / np.pi) * (x + 0.044715 * x ** 3)))


def linear(W, prefix, x):
    return x @ W[prefix + ".weight"].T + W[prefix + ".bias"]


def cat_linear(W, prefix, x, eid):  # CategorySpecificLinear: W[E, in, out], b[E, out]
    return x @ W[prefix + ".W"][eid] + W[prefix + ".b"][eid]


def attention(q, k, v, heads, mask):
    T, D = q.shape
    dh = D // heads
    out = np.zeros((T, D))
    for h in range(heads):
        s = q[:, h * dh:(h + 1) * dh] @ k[:, h * dh:(h + 1) * dh].T / np.sqrt(dh)
        if mask is not None:
            s = np.where(mask[None, :], s, -np.inf)
        if mask is not None and not mask.any():
            continue
        s = s - s.max(-1, keepdims=True)
        p = np.exp(s)
        p = p / p.sum(-1, keepdims=True)
        out[:, h * dh:(h + 1) * dh] = p @ v[:, h * dh:(h + 1) * dh]
    return out


def chunk(ckpt, inputs, eid, use_spatial=True):
    cfg = json.load(open(os.path.join(ckpt, "config.json")))
    W = read_safetensors(os.path.join(ckpt, "model.safetensors"))
    P = "action_head."
    heads = cfg["diffusion_model_cfg"]["num_attention_heads"]
    H, N = cfg["action_horizon"], cfg["num_inference_timesteps"]
    hidden = W[P + "position_embedding.weight"].shape[1]
    layers = len({k.split(".")[3] for k in W if k.startswith(P + "model.transformer_blocks.")})
    vl = layer_norm(inputs["vl_features"], W[P + "vlln.weight"], W[P + "vlln.bias"], 1e-5)
    img = inputs["image_mask"] != 0
    att = inputs["attention_mask"] != 0
    s = cat_linear(W, P + "state_encoder.layer2",
                   np.maximum(cat_linear(W, P + "state_encoder.layer1", inputs["state"][None, :], eid), 0), eid)
    z_spatial = 0.0
    if use_spatial and P + "spatial_mlp.fc1.weight" in W:
        if "displacement" in inputs:
            d = inputs["displacement"]
        else:
            d = inputs["target_point"] - inputs["gripper_point"]
        z_spatial = linear(W, P + "spatial_mlp.fc2", np.maximum(linear(W, P + "spatial_mlp.fc1", d[None, :]), 0))
    t_in = W[P + "model.timestep_encoder.timestep_embedder.linear_1.weight"].shape[1]
    x = inputs["noise"].copy()
    for k in range(N):
        tb = int(k / N * 1000)
        half = t_in // 2
        f = np.exp(-np.log(10000.0) * np.arange(half) / (half - 1))
        proj = np.concatenate([np.cos(tb * f), np.sin(tb * f)])[None, :]
        te = P + "model.timestep_encoder.timestep_embedder."
        temb = linear(W, te + "linear_2", silu(linear(W, te + "linear_1", proj)))
        cond = temb + z_spatial
        a = cat_linear(W, P + "action_encoder.W1", x, eid)
        half = hidden // 2
        f = np.exp(-np.arange(half) * np.log(10000.0) / half)
        tau = np.concatenate([np.sin(tb * f), np.cos(tb * f)])
        h = silu(cat_linear(W, P + "action_encoder.W2", np.concatenate([a, np.tile(tau, (H, 1))], 1), eid))
        af = cat_linear(W, P + "action_encoder.W3", h, eid) + W[P + "position_embedding.weight"][:H]
        z = np.concatenate([s, af], 0)
        for i in range(layers):
            b = P + "model.transformer_blocks.%d." % i
            e = linear(W, b + "norm1.linear", silu(cond))
            scale, shift = e[:, :hidden], e[:, hidden:]
            hn = layer_norm(z, eps=1e-5) * (1 + scale) + shift
            q = linear(W, b + "attn1.to_q", hn)
            if i % 2 == 0:
                kv_src = vl
                mask = (~img & att) if i % 4 == 0 else (img & att)
            else:
                kv_src, mask = hn, None
            o = attention(q, linear(W, b + "attn1.to_k", kv_src), linear(W, b + "attn1.to_v", kv_src), heads, mask)
            z = z + linear(W, b + "attn1.to_out.0", o)
            z = z + linear(W, b + "ff.net.2", gelu_tanh(linear(W, b + "ff.net.0.proj", layer_norm(z, eps=1e-5))))
        e = linear(W, P + "model.proj_out_1", silu(cond))
        shift, scale = e[:, :hidden], e[:, hidden:]
        y = linear(W, P + "model.proj_out_2", layer_norm(z, eps=1e-6) * (1 + scale) + shift)
        v = cat_linear(W, P + "action_decoder.layer2",
                       np.maximum(cat_linear(W, P + "action_decoder.layer1", y, eid), 0), eid)[-H:]
        x = x + (1.0 / N) * v
    return x


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    mk = sub.add_parser("make-inputs")
    mk.add_argument("--checkpoint", required=True)
    mk.add_argument("--out", required=True)
    mk.add_argument("--vl-tokens", type=int, default=20)
    mk.add_argument("--seed", type=int, default=7)
    mk.add_argument("--points", action="store_true", help="write target_point/gripper_point instead of d")
    mk.add_argument("--displacement", type=float, nargs=3, default=None)
    mk.add_argument("--gripper", type=float, nargs=3, default=[0.4, 0.1, 0.3],
                    help="gripper point with --points; target = gripper + displacement")
    cmp_ = sub.add_parser("compare")
    cmp_.add_argument("--checkpoint", required=True)
    cmp_.add_argument("--inputs", required=True)
    cmp_.add_argument("--embodiment", type=int, required=True)
    cmp_.add_argument("--actual", required=True)
    cmp_.add_argument("--tolerance", type=float, default=1e-4)
    cmp_.add_argument("--no-spatial", action="store_true")
    args = ap.parse_args()
    if args.cmd == "make-inputs":
        cfg = json.load(open(os.path.join(args.checkpoint, "config.json")))
        rng = np.random.default_rng(args.seed)
        L, S, A, H = args.vl_tokens, cfg["max_state_dim"], cfg["max_action_dim"], cfg["action_horizon"]
        img = np.zeros(L, np.int8)
        img[2:L // 2] = 1  # image tokens in the middle, text around them, as Eagle lays them out
        att = np.ones(L, np.int8)
        att[:2] = 0  # left padding
        t = {"state": ("F32", rng.standard_normal(S).astype(np.float32)),
             "vl_features": ("F32", rng.standard_normal((L, cfg["backbone_embedding_dim"])).astype(np.float32)),
             "image_mask": ("I8", img), "attention_mask": ("I8", att),
             "noise": ("F32", rng.standard_normal((H, A)).astype(np.float32))}
        d = np.array(args.displacement if args.displacement else [0.12, -0.05, 0.2], np.float32)
        if args.points:
            g = np.array(args.gripper, np.float32)
            t["target_point"] = ("F32", (g + d).astype(np.float32))
            t["gripper_point"] = ("F32", g)
        else:
            t["displacement"] = ("F32", d)
        write_safetensors(args.out, t)
        return 0
    inputs = read_safetensors(args.inputs)
    want = chunk(args.checkpoint, inputs, args.embodiment, not args.no_spatial)
    got = read_safetensors(args.actual)["action_chunk"]
    err = np.linalg.norm(got - want) / np.linalg.norm(want)
    print("reference vs %s: relative Frobenius error %.3e (tolerance %.1e), |want| = %.3f"
          % (args.actual, err, args.tolerance, np.linalg.norm(want)))
    return 0 if err <= args.tolerance else 1


if __name__ == "__main__":
    sys.exit(main())
