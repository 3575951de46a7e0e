#!/usr/bin/python3
"""The PyTorch peer of `pointact-bench head` for π0.5: the same checkpoint's action expert (with the
paper's spatial MLP), the same prefix K/V, start noise and displacement, run in PyTorch on the CPU in every
configuration the build offers (fp32 eager, optionally TorchScript; dynamic int8 on every quantised engine,
eager and TorchScript), so that pointact is compared against the peer at its best.

It is what a user would otherwise deploy: openpi's denoise step written in plain PyTorch (nn.Linear layers,
RMSNorm with the adaRMS modulation, GQA attention over the backbone's cached prefix K/V plus the actions'
own K/V, half-split RoPE, GeGLU), the prefix converted from bf16 once per call (pointact's "cold" case: a
new observation every chunk), 10 Euler steps from t = 1. Written from openpi's semantics (models/README.md,
"π0.5 action expert"); it shares no code with pointact.

  /usr/bin/python3 bench/peer/pi05_expert_torch.py --checkpoint DIR [--checkpoint DIR ...] --io DIR
      [--threads 1,2] [--precision fp32,int8] [--engines all|E,E] [--no-jit] [--fp32-jit] [--chunks 5]
      [--json OUT.json]

--io is the folder `pointact-bench head --save-io` wrote for these checkpoints: inputs-hH.safetensors per
horizon and pointact-hH-PREC.safetensors (pointact's chunk, compared against the peer's). Needs Debian's
python3-torch; never needed by the tests.
"""
import argparse
import json
import math
import os
import platform
import sys
import time

import numpy as np
import torch
from torch import nn

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from peer_common import as_f32, open_safetensors, run_all  # noqa: E402

VARIANTS = {"gemma_300m": (8, 1, 256), "gemma_300m_lora": (8, 1, 256), "dummy": (8, 1, 16)}
EXPERT = "paligemma_with_expert.gemma_expert.model."


def linear(W, prefix, bias=True):
    w = as_f32(W[prefix + ".weight"])
    lin = nn.Linear(w.shape[1], w.shape[0], bias=bias)
    with torch.no_grad():
        lin.weight.copy_(w)
        if bias:
            lin.bias.copy_(as_f32(W[prefix + ".bias"]))
    return lin


class Pi05Expert(nn.Module):
    def __init__(self, ckpt):
        super().__init__()
        cfg = json.load(open(os.path.join(ckpt, "config.json")))
        W = open_safetensors(os.path.join(ckpt, "model.safetensors"))
        r = "model." if ("model." + EXPERT + "layers.0.self_attn.q_proj.weight") in W else ""
        self.heads, self.kv, self.hd = VARIANTS[cfg["action_expert_variant"]]
        self.horizon = cfg.get("chunk_size", cfg.get("action_horizon"))
        self.steps = cfg.get("num_inference_steps", 10)
        self.min_period, self.max_period = cfg.get("min_period", 4e-3), cfg.get("max_period", 4.0)
        E = r + EXPERT
        depth = 0
        while (E + "layers.%d.self_attn.q_proj.weight" % depth) in W:
            depth += 1
        self.act_in, self.act_out = linear(W, r + "action_in_proj"), linear(W, r + "action_out_proj")
        self.time_in, self.time_out = linear(W, r + "time_mlp_in"), linear(W, r + "time_mlp_out")
        self.width = self.act_in.out_features
        self.spatial = (r + "spatial_mlp.fc1.weight") in W
        if self.spatial:
            self.sp1, self.sp2 = linear(W, r + "spatial_mlp.fc1"), linear(W, r + "spatial_mlp.fc2")
        self.layers = nn.ModuleList()
        for i in range(depth):
            p = E + "layers.%d." % i
            m = nn.Module()
            m.ada1, m.ada2 = linear(W, p + "input_layernorm.dense"), linear(W, p + "post_attention_layernorm.dense")
            m.q, m.k, m.v, m.o = (linear(W, p + "self_attn.%s_proj" % n, False) for n in "qkvo")
            m.gate, m.up, m.down = (linear(W, p + "mlp.%s_proj" % n, False) for n in ("gate", "up", "down"))
            self.layers.append(m)
        self.final = linear(W, E + "norm.dense")

    def ada_rms(self, x, mod):
        scale, shift, gate = mod.chunk(3, -1)
        normed = x * torch.rsqrt(x.pow(2).mean(-1, keepdim=True) + 1e-6)
        return normed * (1 + scale) + shift, gate

    def rope(self, x, cos, sin):  # x [rows, heads, hd]; half-split rotation
        x1, x2 = x.chunk(2, -1)
        return torch.cat([x1 * cos - x2 * sin, x2 * cos + x1 * sin], -1)

    @torch.no_grad()
    def forward(self, prefix_k, prefix_v, prefix_valid, noise, displacement):
        F = torch.nn.functional
        H, heads, kv, hd, w = self.horizon, self.heads, self.kv, self.hd, self.width
        group = heads // kv
        pk, pv = prefix_k.float(), prefix_v.float()  # the backbone's bf16 cache, once per call
        P = pk.shape[1]
        valid = prefix_valid
        keys_ok = torch.cat([valid, torch.ones(H, dtype=torch.bool)])
        pos = valid.sum().float() + torch.arange(H, dtype=torch.float32)
        inv_freq = 10000.0 ** (-2.0 * torch.arange(hd // 2, dtype=torch.float32) / hd)
        ang = pos[:, None] * inv_freq[None, :]
        cos, sin = torch.cos(ang)[:, None, :], torch.sin(ang)[:, None, :]
        z_sp = self.sp2(F.relu(self.sp1(displacement[None, :]))) if self.spatial else 0.0
        fraction = torch.linspace(0.0, 1.0, w // 2)
        period = self.min_period * (self.max_period / self.min_period) ** fraction
        x = noise.clone()
        dt = -1.0 / self.steps
        for s in range(self.steps):
            t = 1.0 + s * dt
            arg = t * (2.0 * math.pi / period)
            emb = torch.cat([torch.sin(arg), torch.cos(arg)])[None, :]
            cond = F.silu(self.time_out(F.silu(self.time_in(emb)))) + z_sp  # the default injection
            h = self.act_in(x)
            for li, m in enumerate(self.layers):
                n, g1 = self.ada_rms(h, m.ada1(cond))
                q = self.rope(m.q(n).view(H, heads, hd), cos, sin)
                k = self.rope(m.k(n).view(H, kv, hd), cos, sin)
                v = m.v(n).view(H, kv, hd)
                K = torch.cat([pk[li].view(P, kv, hd), k], 0)  # [P + H, kv, hd]
                V = torch.cat([pv[li].view(P, kv, hd), v], 0)
                qg = q.view(H, kv, group, hd).permute(1, 2, 0, 3).reshape(kv, group * H, hd)
                sc = torch.matmul(qg, K.permute(1, 2, 0)) * (hd ** -0.5)  # [kv, group·H, P + H]
                sc = sc.masked_fill(~keys_ok[None, None, :], float("-inf"))
                o = torch.matmul(torch.softmax(sc, -1), V.permute(1, 0, 2))  # [kv, group·H, hd]
                o = o.view(kv, group, H, hd).permute(2, 0, 1, 3).reshape(H, heads * hd)
                h = h + m.o(o) * g1
                n, g2 = self.ada_rms(h, m.ada2(cond))
                h = h + m.down(F.gelu(m.gate(n), approximate="tanh") * m.up(n)) * g2
            n, _ = self.ada_rms(h, self.final(cond))
            x = x + dt * self.act_out(n)
        return x


def read_inputs(path):
    t = open_safetensors(path)

    def bf16(k):
        a = np.array(t[k][2]).reshape(t[k][1])
        return torch.from_numpy((a.astype(np.uint32) << 16).view(np.float32)).to(torch.bfloat16)

    f = lambda k: torch.from_numpy(np.array(t[k][2]).reshape(t[k][1]).astype(np.float32))  # noqa: E731
    return dict(prefix_k=bf16("prefix_k"), prefix_v=bf16("prefix_v"),
                prefix_valid=torch.from_numpy(np.array(t["prefix_valid"][2]) != 0), noise=f("noise"),
                displacement=f("displacement"))


ORDER = ("prefix_k", "prefix_v", "prefix_valid", "noise", "displacement")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoint", action="append", required=True, help="one per horizon")
    ap.add_argument("--io", required=True)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--precision", default="fp32,int8")
    ap.add_argument("--engines", default="all",
                    help="quantised engines to try, comma-separated, or 'all' (every one this build offers but 'none')")
    ap.add_argument("--no-jit", action="store_true", help="skip the TorchScript int8 variants")
    ap.add_argument("--fp32-jit", action="store_true", help="also run fp32 through TorchScript")
    ap.add_argument("--chunks", type=int, default=5)
    ap.add_argument("--warmup", type=int, default=1)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    threads = [int(t) for t in args.threads.split(",")]
    precisions = args.precision.split(",")
    offered = [e for e in torch.backends.quantized.supported_engines if e != "none"]
    engines = offered if args.engines == "all" else args.engines.split(",")
    missing = [e for e in engines if e not in offered]
    if missing:
        print("peer: engine(s) %s not offered by this build (it offers %s)" % (", ".join(missing), ", ".join(offered)),
              file=sys.stderr)
        return 2
    print("peer: torch %s, quantised engines %s, TorchScript variants %s" % (
        torch.__version__, ", ".join(engines) or "none", "off" if args.no_jit else "on"), file=sys.stderr, flush=True)
    rows = []
    for ck in args.checkpoint:
        print("peer: loading %s (fp32) ..." % ck, file=sys.stderr, flush=True)
        t0 = time.time()
        model = Pi05Expert(ck).eval()
        load_s = time.time() - t0
        H = model.horizon
        inputs = read_inputs(os.path.join(args.io, "inputs-h%d.safetensors" % H))
        rows += run_all(model, inputs, ORDER, args.io, precisions, engines, not args.no_jit, args.fp32_jit, threads,
                        args.warmup, args.chunks, load_s)
        del model
    report = dict(report="PyTorch peer (bench/peer/pi05_expert_torch.py)", torch_version=torch.__version__,
                  torch_config=torch.__config__.parallel_info().splitlines()[:6], python=platform.python_version(),
                  quantized_engines=engines, kv_cache="prefix converted from bf16 once per call (= pointact cold)",
                  blas_env="OPENBLAS_CORETYPE=%s" % os.environ.get("OPENBLAS_CORETYPE", "unset"), peer=rows)
    text = json.dumps(report, indent=1)
    if args.json:
        with open(args.json, "w") as f:
            f.write(text + "\n")
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
