#!/usr/bin/python3
"""Writes a GR00T-N1.6-layout or π0.5-layout checkpoint folder with random weights, for tests and benchmarks.

GR00T (--arch gr00t): tensor names and layouts follow shared/docs/gr00t-n1.6-action-head.md
(embodiment-specific layers as W[E, in, out] / b[E, out]; nn.Linear as weight[out, in]). Sizes: "small"
(scaled down, seconds) or "full" (the released N1.6 envelope: 32 blocks, 1536 wide, 2048 VL width;
several GB, never committed). Writes model.safetensors (or shards + model.safetensors.index.json for
"full"), config.json, statistics.json, processor_config.json and embodiment_id.json.

π0.5 (--arch pi05): the action expert of openpi's PyTorch conversion (--layout openpi) or of LeRobot's
pi05 (--layout lerobot: every name under "model."), plus a few backbone tensors and the unused expert
lm_head that real checkpoints carry (the loader must ignore them). Sizes: "small" (openpi's "dummy"
expert: 64 wide, 8 query heads of 16 sharing 1 KV head; 3 layers) or "full" (gemma_300m: 18 layers,
1024 wide, 8 × 256 heads, 1 KV head, MLP 4096; ~0.9 GB in BF16, generated on demand). Writes
model.safetensors, config.json (the layout's own fields) and norm_stats.json (openpi's format).

  /usr/bin/python3 models/tools/make_fixture.py [--arch gr00t|pi05] --size small --out /tmp/fixture
      [--seed 1] [--dtype f32|bf16] [--spatial random|zero-fc2|none] [--horizon N] [--layout openpi|lerobot]
"""
import argparse
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from safetensors_io import write_safetensors  # noqa: E402

SIZES = {
    # hidden, heads, head_dim, ffn, vl, layers, out, S, A, state_hidden, dec_hidden, E, t_in, max_pos, spatial_h
    "small": dict(hidden=64, heads=4, head_dim=16, ffn=256, vl=48, layers=4, out=32, state_dim=8, action_dim=8,
                  state_hidden=40, decoder_hidden=24, embodiments=2, timestep_in=16, max_pos=64, spatial_hidden=16,
                  horizon=6),
    "full": dict(hidden=1536, heads=32, head_dim=48, ffn=6144, vl=2048, layers=32, out=1024, state_dim=128,
                 action_dim=128, state_hidden=1024, decoder_hidden=1024, embodiments=32, timestep_in=256,
                 max_pos=1024, spatial_hidden=1024, horizon=16),
}


def tensors(d, rng, spatial):
    """Yields (name, array[float32]) in a stable order; scales keep activations O(1)."""
    E, hd = d["embodiments"], d["hidden"]

    def lin(out, inp):  # nn.Linear: weight [out, in]
        return (rng.standard_normal((out, inp), dtype=np.float32) / np.sqrt(inp)).astype(np.float32)

    def cat(inp, out):  # CategorySpecificLinear: W [E, in, out]
        return (rng.standard_normal((E, inp, out), dtype=np.float32) / np.sqrt(inp)).astype(np.float32)

    def bias(*shape):
        return (0.1 * rng.standard_normal(shape, dtype=np.float32)).astype(np.float32)

    p = "action_head."
    yield p + "vlln.weight", (1 + 0.1 * rng.standard_normal(d["vl"], dtype=np.float32)).astype(np.float32)
    yield p + "vlln.bias", bias(d["vl"])
    yield p + "state_encoder.layer1.W", cat(d["state_dim"], d["state_hidden"])
    yield p + "state_encoder.layer1.b", bias(E, d["state_hidden"])
    yield p + "state_encoder.layer2.W", cat(d["state_hidden"], hd)
    yield p + "state_encoder.layer2.b", bias(E, hd)
    yield p + "action_encoder.W1.W", cat(d["action_dim"], hd)
    yield p + "action_encoder.W1.b", bias(E, hd)
    yield p + "action_encoder.W2.W", cat(2 * hd, hd)
    yield p + "action_encoder.W2.b", bias(E, hd)
    yield p + "action_encoder.W3.W", cat(hd, hd)
    yield p + "action_encoder.W3.b", bias(E, hd)
    yield p + "position_embedding.weight", (0.1 * rng.standard_normal((d["max_pos"], hd), dtype=np.float32))
    m = p + "model."
    yield m + "timestep_encoder.timestep_embedder.linear_1.weight", lin(hd, d["timestep_in"])
    yield m + "timestep_encoder.timestep_embedder.linear_1.bias", bias(hd)
    yield m + "timestep_encoder.timestep_embedder.linear_2.weight", lin(hd, hd)
    yield m + "timestep_encoder.timestep_embedder.linear_2.bias", bias(hd)
    for i in range(d["layers"]):
        b = m + "transformer_blocks.%d." % i
        kv_in = d["vl"] if i % 2 == 0 else hd
        # Small AdaLN weights, as after training: modulation stays near identity.
        yield b + "norm1.linear.weight", (0.1 * lin(2 * hd, hd)).astype(np.float32)
        yield b + "norm1.linear.bias", bias(2 * hd)
        yield b + "attn1.to_q.weight", lin(hd, hd)
        yield b + "attn1.to_q.bias", bias(hd)
        yield b + "attn1.to_k.weight", lin(hd, kv_in)
        yield b + "attn1.to_k.bias", bias(hd)
        yield b + "attn1.to_v.weight", lin(hd, kv_in)
        yield b + "attn1.to_v.bias", bias(hd)
        yield b + "attn1.to_out.0.weight", (0.5 * lin(hd, hd)).astype(np.float32)
        yield b + "attn1.to_out.0.bias", bias(hd)
        yield b + "ff.net.0.proj.weight", lin(d["ffn"], hd)
        yield b + "ff.net.0.proj.bias", bias(d["ffn"])
        yield b + "ff.net.2.weight", (0.5 * lin(hd, d["ffn"])).astype(np.float32)
        yield b + "ff.net.2.bias", bias(hd)
    yield m + "proj_out_1.weight", (0.1 * lin(2 * hd, hd)).astype(np.float32)
    yield m + "proj_out_1.bias", bias(2 * hd)
    yield m + "proj_out_2.weight", lin(d["out"], hd)
    yield m + "proj_out_2.bias", bias(d["out"])
    yield p + "action_decoder.layer1.W", cat(d["out"], d["decoder_hidden"])
    yield p + "action_decoder.layer1.b", bias(E, d["decoder_hidden"])
    yield p + "action_decoder.layer2.W", cat(d["decoder_hidden"], d["action_dim"])
    yield p + "action_decoder.layer2.b", bias(E, d["action_dim"])
    if spatial != "none":
        h = d["spatial_hidden"]
        yield p + "spatial_mlp.fc1.weight", lin(h, 3)
        yield p + "spatial_mlp.fc1.bias", bias(h)
        fc2 = np.zeros((hd, h), np.float32) if spatial == "zero-fc2" else (0.5 * lin(hd, h)).astype(np.float32)
        yield p + "spatial_mlp.fc2.weight", fc2
        yield p + "spatial_mlp.fc2.bias", np.zeros(hd, np.float32) if spatial == "zero-fc2" else bias(hd)


PI05_SIZES = {
    "small": dict(width=64, depth=3, ffn=128, variant="dummy", heads=8, kv_heads=1, head_dim=16, action_dim=8,
                  horizon=5, steps=10, spatial_hidden=64),
    "full": dict(width=1024, depth=18, ffn=4096, variant="gemma_300m", heads=8, kv_heads=1, head_dim=256,
                 action_dim=32, horizon=50, steps=10, spatial_hidden=1024),
}


def pi05_tensors(d, rng, spatial, root):
    """Yields (name, array[float32]) of a π0.5 checkpoint's action expert (names per openpi's converter)."""
    w, qw, kvw, f = d["width"], d["heads"] * d["head_dim"], d["kv_heads"] * d["head_dim"], d["ffn"]

    def lin(out, inp, gain=1.0):
        return (gain * rng.standard_normal((out, inp), dtype=np.float32) / np.sqrt(inp)).astype(np.float32)

    def bias(n):
        return (0.1 * rng.standard_normal(n, dtype=np.float32)).astype(np.float32)

    def ada():
        # Trained adaRMS regressions start at zero (openpi zero-inits them); small weights, and a gate bias
        # near 1 so that every residual branch contributes.
        b = np.concatenate([0.1 * rng.standard_normal(w), 0.1 * rng.standard_normal(w),
                            1.0 + 0.1 * rng.standard_normal(w)]).astype(np.float32)
        return lin(3 * w, w, 0.1), b

    yield root + "action_in_proj.weight", lin(w, d["action_dim"])
    yield root + "action_in_proj.bias", bias(w)
    yield root + "action_out_proj.weight", lin(d["action_dim"], w)
    yield root + "action_out_proj.bias", bias(d["action_dim"])
    yield root + "time_mlp_in.weight", lin(w, w)
    yield root + "time_mlp_in.bias", bias(w)
    yield root + "time_mlp_out.weight", lin(w, w)
    yield root + "time_mlp_out.bias", bias(w)
    e = root + "paligemma_with_expert.gemma_expert."
    for i in range(d["depth"]):
        l = e + "model.layers.%d." % i
        for norm in ("input_layernorm", "post_attention_layernorm"):
            wt, b = ada()
            yield l + norm + ".dense.weight", wt
            yield l + norm + ".dense.bias", b
        yield l + "self_attn.q_proj.weight", lin(qw, w)
        yield l + "self_attn.k_proj.weight", lin(kvw, w)
        yield l + "self_attn.v_proj.weight", lin(kvw, w)
        yield l + "self_attn.o_proj.weight", lin(w, qw, 0.5)
        yield l + "mlp.gate_proj.weight", lin(f, w)
        yield l + "mlp.up_proj.weight", lin(f, w)
        yield l + "mlp.down_proj.weight", lin(w, f, 0.5)
    wt, b = ada()
    yield e + "model.norm.dense.weight", wt
    yield e + "model.norm.dense.bias", b
    # What a real checkpoint also holds and the expert never reads: its lm_head, and the backbone.
    yield e + "lm_head.weight", lin(16, w)
    yield root + "paligemma_with_expert.paligemma.model.language_model.layers.0.self_attn.q_proj.weight", lin(qw, w)
    if spatial != "none":
        h = d["spatial_hidden"]
        yield root + "spatial_mlp.fc1.weight", lin(h, 3)
        yield root + "spatial_mlp.fc1.bias", bias(h)
        yield root + "spatial_mlp.fc2.weight", (np.zeros((w, h), np.float32) if spatial == "zero-fc2"
                                                 else lin(w, h, 0.5))
        yield root + "spatial_mlp.fc2.bias", np.zeros(w, np.float32) if spatial == "zero-fc2" else bias(w)


def write_pi05(args):
    d = dict(PI05_SIZES[args.size])
    if args.horizon:
        d["horizon"] = args.horizon
    os.makedirs(args.out, exist_ok=True)
    rng = np.random.default_rng(args.seed)
    root = "model." if args.layout == "lerobot" else ""
    items = list(pi05_tensors(d, rng, args.spatial, root))
    write_safetensors(os.path.join(args.out, "model.safetensors"), items, args.dtype)
    if args.layout == "lerobot":
        config = {"type": "pi05", "paligemma_variant": "gemma_2b", "action_expert_variant": d["variant"],
                  "dtype": "bfloat16" if args.dtype == "bf16" else "float32", "n_obs_steps": 1,
                  "chunk_size": d["horizon"], "n_action_steps": d["horizon"], "max_state_dim": 32,
                  "max_action_dim": d["action_dim"], "num_inference_steps": d["steps"],
                  "min_period": 0.004, "max_period": 4.0, "tokenizer_max_length": 200}
    else:
        config = {"action_dim": d["action_dim"], "action_horizon": d["horizon"], "paligemma_variant": "gemma_2b",
                  "action_expert_variant": d["variant"], "precision": "bfloat16" if args.dtype == "bf16" else "float32"}
    with open(os.path.join(args.out, "config.json"), "w") as f:
        json.dump(config, f, indent=1)
    # openpi's norm_stats.json; π0.5 normalises with the 1st / 99th percentiles. Action ranges as a real
    # dataset has them (method.md §3: relative EE position in m, rotation vector in rad, gripper width in m).
    a = d["action_dim"]
    q01 = ([-0.02] * 3 + [-0.1] * 3 + [0.0] + [-1.0] * a)[:a]
    q99 = ([0.02] * 3 + [0.1] * 3 + [0.08] + [1.0] * a)[:a]
    stats = {"norm_stats": {
        "state": {"mean": [0.0] * 8, "std": [1.0] * 8, "q01": [-1.0] * 8, "q99": [1.0] * 8},
        "actions": {"mean": [(x + y) / 2 for x, y in zip(q01, q99)], "std": [(y - x) / 4 for x, y in zip(q01, q99)],
                    "q01": q01, "q99": q99}}}
    with open(os.path.join(args.out, "norm_stats.json"), "w") as f:
        json.dump(stats, f, indent=1)
    total = sum(x.size for _, x in items) * (2 if args.dtype == "bf16" else 4)
    print("wrote %s: pi05 %s (%s layout), %.1f MB" % (args.out, args.size, args.layout, total / 1e6))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", choices=sorted(SIZES), default="small")
    ap.add_argument("--out", required=True)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--dtype", choices=["f32", "bf16"], default="f32")
    ap.add_argument("--spatial", choices=["random", "zero-fc2", "none"], default="random")
    ap.add_argument("--horizon", type=int, default=None)
    ap.add_argument("--arch", choices=["gr00t", "pi05"], default="gr00t")
    ap.add_argument("--layout", choices=["openpi", "lerobot"], default="lerobot",
                    help="pi05 only: tensor names and config.json of openpi's PyTorch conversion or LeRobot's pi05")
    args = ap.parse_args()
    if args.arch == "pi05":
        write_pi05(args)
        return
    d = dict(SIZES[args.size])
    if args.horizon:
        d["horizon"] = args.horizon
    os.makedirs(args.out, exist_ok=True)
    rng = np.random.default_rng(args.seed)
    shard_limit = 2 << 30 if args.size == "full" else 1 << 62
    shards, current, current_bytes, total = [], [], 0, 0
    for name, a in tensors(d, rng, args.spatial):
        nbytes = a.size * (2 if args.dtype == "bf16" else 4)
        if current and current_bytes + nbytes > shard_limit:
            shards.append(current)
            current, current_bytes = [], 0
        current.append((name, a))
        current_bytes += nbytes
        total += nbytes
    shards.append(current)
    if len(shards) == 1:
        write_safetensors(os.path.join(args.out, "model.safetensors"), shards[0], args.dtype)
    else:
        weight_map = {}
        for i, s in enumerate(shards):
            fname = "model-%05d-of-%05d.safetensors" % (i + 1, len(shards))
            print("writing %s (%d tensors)" % (fname, len(s)), file=sys.stderr)
            write_safetensors(os.path.join(args.out, fname), s, args.dtype)
            weight_map.update({n: fname for n, _ in s})
        with open(os.path.join(args.out, "model.safetensors.index.json"), "w") as f:
            json.dump({"metadata": {"total_size": total}, "weight_map": weight_map}, f, indent=1)
    config = {
        "model_type": "Gr00tN1d6", "action_horizon": d["horizon"], "max_action_dim": d["action_dim"],
        "max_state_dim": d["state_dim"], "input_embedding_dim": d["hidden"], "backbone_embedding_dim": d["vl"],
        "hidden_size": d["out"], "max_num_embodiments": d["embodiments"], "num_inference_timesteps": 4,
        "num_timestep_buckets": 1000, "use_alternate_vl_dit": True, "attend_text_every_n_blocks": 2,
        "diffusion_model_cfg": {"num_layers": d["layers"], "num_attention_heads": d["heads"],
                                "attention_head_dim": d["head_dim"], "output_dim": d["out"],
                                "norm_eps": 1e-5, "final_norm_eps": 1e-6},
    }
    with open(os.path.join(args.out, "config.json"), "w") as f:
        json.dump(config, f, indent=1)
    tags = ["new_embodiment", "libero_panda"][: d["embodiments"]] if d["embodiments"] <= 2 else None
    ids = {"new_embodiment": 0, "libero_panda": 1} if tags else {"new_embodiment": 10, "libero_panda": 2}
    with open(os.path.join(args.out, "embodiment_id.json"), "w") as f:
        json.dump(ids, f, indent=1)
    # Ranges of method.md §3's layout as a real dataset has them (relative EE position in m, rotation
    # vector in rad, absolute gripper width in m, then any extra dimensions), so that chunks of the random
    # head pass the runtime's safety envelope as a trained policy's would.
    def action_statistics(a):
        lo = ([-0.02] * 3 + [-0.1] * 3 + [0.0] + [-1.0] * a)[:a]
        hi = ([0.02] * 3 + [0.1] * 3 + [0.08] + [1.0] * a)[:a]
        return {"min": lo, "max": hi, "mean": [(x + y) / 2 for x, y in zip(lo, hi)],
                "std": [(y - x) / 4 for x, y in zip(lo, hi)]}

    stats = {}
    for tag in ids:
        a = d["action_dim"]
        stats[tag] = {
            "state": {"eef": {"min": [-1.0] * d["state_dim"], "max": [1.0] * d["state_dim"],
                              "mean": [0.0] * d["state_dim"], "std": [1.0] * d["state_dim"]}},
            "action": {"eef": action_statistics(a)},
        }
    with open(os.path.join(args.out, "statistics.json"), "w") as f:
        json.dump(stats, f, indent=1)
    with open(os.path.join(args.out, "processor_config.json"), "w") as f:
        json.dump({"processor_class": "Gr00tN1d6Processor",
                   "processor_kwargs": {"max_state_dim": d["state_dim"], "max_action_dim": d["action_dim"],
                                        "max_action_horizon": d["horizon"], "use_percentiles": False,
                                        "clip_outliers": True}}, f, indent=1)
    print("wrote %s: %s, %d shard(s), %.1f MB" % (args.out, args.size, len(shards), total / 1e6))


if __name__ == "__main__":
    main()
