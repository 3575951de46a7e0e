#!/usr/bin/python3
"""The PyTorch peer of `pointact-bench head`: the same GR00T N1.6 checkpoint's action head (with the paper's
spatial MLP), the same inputs and start noise, run in PyTorch on the CPU in every configuration the build offers, so that pointact is compared
against the peer at its best: fp32 eager (TorchScript with --fp32-jit: measured no faster here, and
memory-hungry), and dynamic int8 (torch.ao.quantization.quantize_dynamic on every nn.Linear) on every
quantised engine (Debian's torch 1.13: qnnpack and onednn; fbgemm where built), eager and TorchScript
(trace + freeze + optimize_for_inference).

It is what a user would otherwise deploy: nn.Linear layers sliced to one embodiment, attention written out
(PyTorch 1.13 has no fused SDPA), the cross-attention K/V over the VL tokens computed once per call and
reused by the four Euler steps (pointact's "cold" case: a new VL sample every chunk). Written from
shared/docs/gr00t-n1.6-action-head.md; it shares no code with pointact.

  /usr/bin/python3 bench/peer/gr00t_head_torch.py --checkpoint DIR [--checkpoint DIR ...] --embodiment ID
      --io DIR [--threads 1,2] [--precision fp32,int8] [--engines all|E,E] [--no-jit] [--fp32-jit]
      [--chunks 10] [--json OUT.json]

--io is the folder `pointact-bench head --save-io` wrote: inputs-hH.safetensors per horizon (the peer's
inputs) and pointact-hH-PREC.safetensors (pointact's chunk, compared against the peer's fp32 chunk).
Needs Debian's python3-torch (bench/compare.sh installs it); never needed by the tests.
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


def load_checkpoint(ckpt):
    index = os.path.join(ckpt, "model.safetensors.index.json")
    files = sorted(set(json.load(open(index))["weight_map"].values())) if os.path.exists(index) else ["model.safetensors"]
    tensors = {}
    for f in files:
        tensors.update(open_safetensors(os.path.join(ckpt, f)))
    return tensors


def make_linear(w, b):
    lin = nn.Linear(w.shape[1], w.shape[0])
    with torch.no_grad():
        lin.weight.copy_(w)
        lin.bias.copy_(b)
    return lin


class Gr00tHead(nn.Module):
    def __init__(self, ckpt, eid):
        super().__init__()
        cfg = json.load(open(os.path.join(ckpt, "config.json")))
        W = load_checkpoint(ckpt)
        P = "action_head."
        self.heads = cfg["diffusion_model_cfg"]["num_attention_heads"]
        self.horizon, self.steps = cfg["action_horizon"], cfg["num_inference_timesteps"]
        self.hidden = W[P + "position_embedding.weight"][1][1]
        self.layers = len({k.split(".")[3] for k in W if k.startswith(P + "model.transformer_blocks.")})

        def lin(prefix):
            return make_linear(as_f32(W[prefix + ".weight"]), as_f32(W[prefix + ".bias"]))

        def cat(prefix):  # CategorySpecificLinear W[E, in, out] → this embodiment's nn.Linear
            return make_linear(as_f32(W[prefix + ".W"], eid).t().contiguous(), as_f32(W[prefix + ".b"], eid))

        self.vlln = nn.LayerNorm(as_f32(W[P + "vlln.weight"]).shape[0], eps=1e-5)
        with torch.no_grad():
            self.vlln.weight.copy_(as_f32(W[P + "vlln.weight"]))
            self.vlln.bias.copy_(as_f32(W[P + "vlln.bias"]))
        self.state1, self.state2 = cat(P + "state_encoder.layer1"), cat(P + "state_encoder.layer2")
        self.act1, self.act2, self.act3 = (cat(P + "action_encoder.W%d" % i) for i in (1, 2, 3))
        self.register_buffer("pos_emb", as_f32(W[P + "position_embedding.weight"])[: self.horizon].clone())
        self.dec1, self.dec2 = cat(P + "action_decoder.layer1"), cat(P + "action_decoder.layer2")
        te = P + "model.timestep_encoder.timestep_embedder."
        self.t1, self.t2 = lin(te + "linear_1"), lin(te + "linear_2")
        self.t_in = self.t1.in_features
        self.spatial = P + "spatial_mlp.fc1.weight" in W
        if self.spatial:
            self.sp1, self.sp2 = lin(P + "spatial_mlp.fc1"), lin(P + "spatial_mlp.fc2")
        self.blocks = nn.ModuleList()
        for i in range(self.layers):
            b = P + "model.transformer_blocks.%d." % i
            m = nn.Module()
            m.ada, m.q, m.k, m.v = lin(b + "norm1.linear"), lin(b + "attn1.to_q"), lin(b + "attn1.to_k"), lin(b + "attn1.to_v")
            m.o, m.ff0, m.ff2 = lin(b + "attn1.to_out.0"), lin(b + "ff.net.0.proj"), lin(b + "ff.net.2")
            self.blocks.append(m)
        self.proj_out_1, self.proj_out_2 = lin(P + "model.proj_out_1"), lin(P + "model.proj_out_2")

    def attention(self, q, k, v, mask):
        T, D = q.shape
        dh = D // self.heads
        qh = q.view(T, self.heads, dh).transpose(0, 1)
        kh = k.view(-1, self.heads, dh).transpose(0, 1)
        vh = v.view(-1, self.heads, dh).transpose(0, 1)
        s = torch.matmul(qh, kh.transpose(1, 2)) / math.sqrt(dh)
        if mask is not None:
            if not bool(mask.any()):
                return torch.zeros_like(q)
            s = s.masked_fill(~mask[None, None, :], float("-inf"))
        return torch.matmul(torch.softmax(s, -1), vh).transpose(0, 1).reshape(T, D)

    @torch.no_grad()
    def forward(self, state, vl, image_mask, attention_mask, noise, displacement):
        H, N, hd = self.horizon, self.steps, self.hidden
        F = torch.nn.functional
        vl = self.vlln(vl)
        text_mask, img_mask = (~image_mask) & attention_mask, image_mask & attention_mask
        s = self.state2(F.relu(self.state1(state[None, :])))
        z_spatial = self.sp2(F.relu(self.sp1(displacement[None, :]))) if self.spatial else 0.0
        # Cross-attention K/V depend only on the VL tokens: once per call, as upstream's CrossAttnKVCache.
        kv = {i: (blk.k(vl), blk.v(vl)) for i, blk in enumerate(self.blocks) if i % 2 == 0}
        x = noise.clone()
        for step in range(N):
            tb = int(step / N * 1000)
            half = self.t_in // 2
            f = torch.exp(-math.log(10000.0) * torch.arange(half, dtype=torch.float32) / (half - 1))
            proj = torch.cat([torch.cos(tb * f), torch.sin(tb * f)])[None, :]
            temb = self.t2(F.silu(self.t1(proj)))
            cond = F.silu(temb + z_spatial)
            a = self.act1(x)
            half = hd // 2
            f = torch.exp(-torch.arange(half, dtype=torch.float32) * math.log(10000.0) / half)
            tau = torch.cat([torch.sin(tb * f), torch.cos(tb * f)])
            h = F.silu(self.act2(torch.cat([a, tau.expand(H, hd)], 1)))
            z = torch.cat([s, self.act3(h) + self.pos_emb], 0)
            for i, blk in enumerate(self.blocks):
                e = blk.ada(cond)
                scale, shift = e[:, :hd], e[:, hd:]
                hn = F.layer_norm(z, (hd,), eps=1e-5) * (1 + scale) + shift
                q = blk.q(hn)
                if i % 2 == 0:
                    k, v = kv[i]
                    o = self.attention(q, k, v, text_mask if i % 4 == 0 else img_mask)
                else:
                    o = self.attention(q, blk.k(hn), blk.v(hn), None)
                z = z + blk.o(o)
                z = z + blk.ff2(F.gelu(blk.ff0(F.layer_norm(z, (hd,), eps=1e-5)), approximate="tanh"))
            e = self.proj_out_1(cond)
            shift, scale = e[:, :hd], e[:, hd:]
            y = self.proj_out_2(F.layer_norm(z[1:], (hd,), eps=1e-6) * (1 + scale) + shift)
            x = x + (1.0 / N) * self.dec2(F.relu(self.dec1(y)))
        return x


def read_inputs(path):
    t = open_safetensors(path)
    f = lambda k: torch.from_numpy(np.array(t[k][2]).reshape(t[k][1]).astype(np.float32))
    b = lambda k: torch.from_numpy(np.array(t[k][2]).reshape(t[k][1]) != 0)
    return dict(state=f("state"), vl=f("vl_features"), image_mask=b("image_mask"), attention_mask=b("attention_mask"),
                noise=f("noise"), displacement=f("displacement"))


ORDER = ("state", "vl", "image_mask", "attention_mask", "noise", "displacement")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoint", action="append", required=True, help="one per horizon")
    ap.add_argument("--embodiment", type=int, required=True)
    ap.add_argument("--io", required=True)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--precision", default="fp32,int8")
    ap.add_argument("--engines", default="all",
                    help="quantised engines to try, comma-separated, or 'all' (every one this build offers but 'none')")
    ap.add_argument("--no-jit", action="store_true", help="skip the TorchScript (trace + freeze + optimise) int8 variants")
    # Measured at full size on this machine (H16): 6.1 s vs eager's 5.5 s on 1 thread, 6.37 s vs 6.33 s on 2,
    # and about 20 GB resident while freezing, which got the peer OOM-killed on a 24 GB machine once the int8
    # copies followed. Off unless asked for.
    ap.add_argument("--fp32-jit", action="store_true",
                    help="also run fp32 through TorchScript (no faster here, and ~20 GB while freezing at full size)")
    ap.add_argument("--chunks", type=int, default=10)
    ap.add_argument("--warmup", type=int, default=1)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    threads = [int(t) for t in args.threads.split(",")]
    precisions = args.precision.split(",")
    offered = [e for e in torch.backends.quantized.supported_engines if e != "none"]
    if args.engines == "all":
        engines = offered
    else:
        engines = args.engines.split(",")
        missing = [e for e in engines if e not in offered]
        if missing:
            print("peer: engine(s) %s not offered by this build (it offers %s)" % (", ".join(missing), ", ".join(offered)),
                  file=sys.stderr)
            return 2
    print("peer: torch %s, quantised engines %s, TorchScript variants %s" % (
        torch.__version__, ", ".join(engines) or "none", "off" if args.no_jit else "on"), file=sys.stderr, flush=True)
    rows = []
    for ck in args.checkpoint:
        print("peer: loading %s (embodiment %d, fp32) ..." % (ck, args.embodiment), file=sys.stderr, flush=True)
        t0 = time.time()
        model = Gr00tHead(ck, args.embodiment).eval()
        load_s = time.time() - t0
        H = model.horizon
        inputs = read_inputs(os.path.join(args.io, "inputs-h%d.safetensors" % H))
        rows += run_all(model, inputs, ORDER, args.io, precisions, engines, not args.no_jit, args.fp32_jit, threads,
                        args.warmup, args.chunks, load_s)
        del model
    blas = os.path.realpath("/etc/alternatives/libblas.so.3-%s-linux-gnu" % platform.machine())
    blas += " (OPENBLAS_CORETYPE=%s, OPENBLAS_NUM_THREADS=%s)" % (
        os.environ.get("OPENBLAS_CORETYPE", "unset"), os.environ.get("OPENBLAS_NUM_THREADS", "unset"))
    report = dict(report="PyTorch peer (bench/peer/gr00t_head_torch.py)", torch_version=torch.__version__, blas=blas,
                  torch_config=torch.__config__.parallel_info().splitlines()[:6], python=platform.python_version(),
                  quantized_engines=engines, kv_cache="cross-attention K/V once per call (= pointact cold)", peer=rows)
    text = json.dumps(report, indent=1)
    if args.json:
        with open(args.json, "w") as f:
            f.write(text + "\n")
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
