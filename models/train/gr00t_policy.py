"""A scaled-down GR00T N1.6 action head in PyTorch, for training: the same computation as pointact's head
(shared/docs/gr00t-n1.6-action-head.md; tests/models/reference_head.py is its float64 reference), batched,
with parameters named exactly as the checkpoint tensors pointact-convert reads, and the paper's spatial
MLP (method.md §2: two layers, ReLU, second layer zero-initialised, added to the timestep embedding that
feeds every AdaLN consumer) as an option.

Flow matching as Isaac-GR00T's gr00t_n1d6.py trains it: t = 0.999 · (1 − u), u ~ Beta(1.5, 1);
x_t = (1 − t)·ε + t·a; the model regresses a − ε at the timestep bucket ⌊1000·t⌋. Inference: 4 Euler steps
from t = 0 at buckets ⌊1000·k/4⌋, as the runtime runs them.
"""
import json
import math
import os
import sys

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools"))
from safetensors_io import open_safetensors, write_safetensors  # noqa: E402

# Sizes of the demo policy: the "small" fixture's shape with the runtime's 8-D state and 7-D action.
DEFAULT_DIMS = dict(hidden=64, heads=4, head_dim=16, ffn=256, vl=48, layers=4, out=32, state_dim=8, action_dim=7,
                    state_hidden=64, decoder_hidden=64, embodiments=1, timestep_in=64, max_pos=32,
                    spatial_hidden=64, horizon=16, steps=4)
EMBODIMENT = "new_embodiment"
D_INIT_SCALE = 10.0


def sinusoid_timestep(tb, t_in):
    """The timestep encoder's projection of bucket tb (B,) → (B, t_in): [cos, sin]."""
    half = t_in // 2
    f = torch.exp(-math.log(10000.0) * torch.arange(half, dtype=torch.float32) / (half - 1))
    a = tb[:, None].float() * f[None, :]
    return torch.cat([torch.cos(a), torch.sin(a)], 1)


def sinusoid_action(tb, hidden):
    """The action encoder's τ of bucket tb (B,) → (B, hidden): [sin, cos]."""
    half = hidden // 2
    f = torch.exp(-torch.arange(half, dtype=torch.float32) * math.log(10000.0) / half)
    a = tb[:, None].float() * f[None, :]
    return torch.cat([torch.sin(a), torch.cos(a)], 1)


class CategoryLinear(nn.Module):
    """CategorySpecificLinear with one embodiment: W [E, in, out], b [E, out]."""

    def __init__(self, inp, out, embodiments):
        super().__init__()
        self.W = nn.Parameter(torch.empty(embodiments, inp, out))
        nn.init.normal_(self.W, std=1.0 / math.sqrt(inp))
        self.b = nn.Parameter(torch.zeros(embodiments, out))

    def forward(self, x):
        return x @ self.W[0] + self.b[0]


class Block(nn.Module):
    def __init__(self, d, kv_in):
        super().__init__()
        hd = d["hidden"]
        self.norm1 = nn.Module()
        self.norm1.linear = nn.Linear(hd, 2 * hd)
        self.attn1 = nn.Module()
        self.attn1.to_q, self.attn1.to_k, self.attn1.to_v = nn.Linear(hd, hd), nn.Linear(kv_in, hd), nn.Linear(kv_in, hd)
        self.attn1.to_out = nn.ModuleList([nn.Linear(hd, hd)])
        self.ff = nn.Module()
        self.ff.net = nn.ModuleList([nn.Module(), nn.Identity(), nn.Linear(d["ffn"], hd)])
        self.ff.net[0].proj = nn.Linear(hd, d["ffn"])
        # AdaLN-Zero style start: modulation at identity.
        nn.init.zeros_(self.norm1.linear.weight)
        nn.init.zeros_(self.norm1.linear.bias)


class Gr00tPolicy(nn.Module):
    def __init__(self, dims=None, spatial=False):
        super().__init__()
        d = dict(DEFAULT_DIMS, **(dims or {}))
        self.d, self.spatial = d, spatial
        hd, E = d["hidden"], d["embodiments"]
        self.vlln = nn.LayerNorm(d["vl"], eps=1e-5)
        self.state_encoder = nn.Module()
        self.state_encoder.layer1 = CategoryLinear(d["state_dim"], d["state_hidden"], E)
        self.state_encoder.layer2 = CategoryLinear(d["state_hidden"], hd, E)
        self.action_encoder = nn.Module()
        self.action_encoder.W1 = CategoryLinear(d["action_dim"], hd, E)
        self.action_encoder.W2 = CategoryLinear(2 * hd, hd, E)
        self.action_encoder.W3 = CategoryLinear(hd, hd, E)
        self.position_embedding = nn.Embedding(d["max_pos"], hd)
        nn.init.normal_(self.position_embedding.weight, std=0.02)
        self.model = nn.Module()
        self.model.timestep_encoder = nn.Module()
        te = nn.Module()
        te.linear_1, te.linear_2 = nn.Linear(d["timestep_in"], hd), nn.Linear(hd, hd)
        self.model.timestep_encoder.timestep_embedder = te
        self.model.transformer_blocks = nn.ModuleList(
            [Block(d, d["vl"] if i % 2 == 0 else hd) for i in range(d["layers"])])
        self.model.proj_out_1 = nn.Linear(hd, 2 * hd)
        nn.init.zeros_(self.model.proj_out_1.weight)
        nn.init.zeros_(self.model.proj_out_1.bias)
        self.model.proj_out_2 = nn.Linear(hd, d["out"])
        self.action_decoder = nn.Module()
        self.action_decoder.layer1 = CategoryLinear(d["out"], d["decoder_hidden"], E)
        self.action_decoder.layer2 = CategoryLinear(d["decoder_hidden"], d["action_dim"], E)
        if spatial:
            self.spatial_mlp = nn.Module()
            self.spatial_mlp.fc1 = nn.Linear(3, d["spatial_hidden"])
            self.spatial_mlp.fc2 = nn.Linear(d["spatial_hidden"], hd)
            # d arrives in metres (|d| ~ 0.01–0.4): a first layer initialised for O(1) inputs would see
            # pre-activations ~10× too small and learn d slowly. Its init is scaled by D_INIT_SCALE (an
            # init only: the runtime's MLP(d) is unchanged).
            with torch.no_grad():
                self.spatial_mlp.fc1.weight.mul_(D_INIT_SCALE)
            # The paper's zero-initialised second layer: training starts from the baseline's function.
            nn.init.zeros_(self.spatial_mlp.fc2.weight)
            nn.init.zeros_(self.spatial_mlp.fc2.bias)

    @staticmethod
    def _attend(q, k, v, heads, mask):
        B, T, D = q.shape
        dh = D // heads
        qh = q.view(B, T, heads, dh).transpose(1, 2)
        kh = k.view(B, -1, heads, dh).transpose(1, 2)
        vh = v.view(B, -1, heads, dh).transpose(1, 2)
        s = qh @ kh.transpose(-1, -2) / math.sqrt(dh)
        if mask is None:
            return (torch.softmax(s, -1) @ vh).transpose(1, 2).reshape(B, T, D)
        s = s.masked_fill(~mask[:, None, None, :], float("-inf"))
        p = torch.softmax(s, -1)
        # No attended key at all: the runtime's attention gives zeros.
        p = torch.where(mask.any(-1)[:, None, None, None], p, torch.zeros_like(p))
        return (p @ vh).transpose(1, 2).reshape(B, T, D)

    def context(self, state, vl, image_mask, attention_mask, displacement):
        """What stays fixed over the Euler steps of one chunk: state token, VL tokens, masks, z_spatial."""
        s = self.state_encoder.layer2(F.relu(self.state_encoder.layer1(state)))[:, None, :]
        vl = self.vlln(vl)
        text = (~image_mask) & attention_mask
        img = image_mask & attention_mask
        z_spatial = None
        if self.spatial:
            z_spatial = self.spatial_mlp.fc2(F.relu(self.spatial_mlp.fc1(displacement)))
        return s, vl, text, img, z_spatial

    def velocity(self, ctx, x, tb):
        """The head's output for noisy actions x (B, H, A) at buckets tb (B,): the flow's velocity."""
        s, vl, text, img, z_spatial = ctx
        d = self.d
        hd, H = d["hidden"], x.shape[1]
        te = self.model.timestep_encoder.timestep_embedder
        temb = te.linear_2(F.silu(te.linear_1(sinusoid_timestep(tb, d["timestep_in"]))))
        cond = temb if z_spatial is None else temb + z_spatial
        c = F.silu(cond)[:, None, :]
        a = self.action_encoder.W1(x)
        tau = sinusoid_action(tb, hd)[:, None, :].expand(-1, H, -1)
        h = F.silu(self.action_encoder.W2(torch.cat([a, tau], -1)))
        af = self.action_encoder.W3(h) + self.position_embedding.weight[:H][None]
        z = torch.cat([s, af], 1)
        for i, blk in enumerate(self.model.transformer_blocks):
            e = blk.norm1.linear(c)
            scale, shift = e[..., :hd], e[..., hd:]
            hn = F.layer_norm(z, (hd,), eps=1e-5) * (1 + scale) + shift
            q = blk.attn1.to_q(hn)
            if i % 2 == 0:
                o = self._attend(q, blk.attn1.to_k(vl), blk.attn1.to_v(vl), d["heads"], text if i % 4 == 0 else img)
            else:
                o = self._attend(q, blk.attn1.to_k(hn), blk.attn1.to_v(hn), d["heads"], None)
            z = z + blk.attn1.to_out[0](o)
            z = z + blk.ff.net[2](F.gelu(blk.ff.net[0].proj(F.layer_norm(z, (hd,), eps=1e-5)), approximate="tanh"))
        e = self.model.proj_out_1(c)
        shift, scale = e[..., :hd], e[..., hd:]
        y = self.model.proj_out_2(F.layer_norm(z, (hd,), eps=1e-6) * (1 + scale) + shift)
        return self.action_decoder.layer2(F.relu(self.action_decoder.layer1(y)))[:, -H:]

    def loss(self, batch, generator):
        a = batch["action"]
        B = a.shape[0]
        eps = torch.randn(a.shape, generator=generator)
        u = torch.distributions.Beta(1.5, 1.0).sample((B,))
        t = 0.999 * (1.0 - u)
        x_t = (1 - t)[:, None, None] * eps + t[:, None, None] * a
        tb = torch.floor(t * 1000).long()
        ctx = self.context(batch["state"], batch["vl"], batch["image_mask"], batch["attention_mask"],
                           batch["displacement"])
        return F.mse_loss(self.velocity(ctx, x_t, tb), a - eps)

    @torch.no_grad()
    def sample(self, state, vl, image_mask, attention_mask, displacement, noise):
        """A chunk of normalised actions from `noise` (B, H, A), as pointact's head computes it."""
        ctx = self.context(state, vl, image_mask, attention_mask, displacement)
        x, N = noise.clone(), self.d["steps"]
        for k in range(N):
            tb = torch.full((x.shape[0],), int(k / N * 1000), dtype=torch.long)
            x = x + (1.0 / N) * self.velocity(ctx, x, tb)
        return x

    def checkpoint_tensors(self):
        """(name, float32 array) in the GR00T N1.6 checkpoint layout."""
        for name, p in self.state_dict().items():
            yield "action_head." + name, p.detach().cpu().numpy().astype(np.float32)


def save_checkpoint(model, out_dir, stats, extra_config=None):
    """model.safetensors, config.json, statistics.json, processor_config.json, embodiment_id.json."""
    os.makedirs(out_dir, exist_ok=True)
    d = model.d
    write_safetensors(os.path.join(out_dir, "model.safetensors"), list(model.checkpoint_tensors()), "f32")
    config = {
        "model_type": "Gr00tN1d6", "action_horizon": d["horizon"], "max_action_dim": d["action_dim"],
        "max_state_dim": d["state_dim"], "input_embedding_dim": d["hidden"], "backbone_embedding_dim": d["vl"],
        "hidden_size": d["out"], "max_num_embodiments": d["embodiments"], "num_inference_timesteps": d["steps"],
        "num_timestep_buckets": 1000, "use_alternate_vl_dit": True, "attend_text_every_n_blocks": 2,
        "diffusion_model_cfg": {"num_layers": d["layers"], "num_attention_heads": d["heads"],
                                "attention_head_dim": d["head_dim"], "output_dim": d["out"],
                                "norm_eps": 1e-5, "final_norm_eps": 1e-6},
    }
    config.update(extra_config or {})
    with open(os.path.join(out_dir, "config.json"), "w") as f:
        json.dump(config, f, indent=1)
    with open(os.path.join(out_dir, "statistics.json"), "w") as f:
        json.dump({EMBODIMENT: stats}, f, indent=1)
    with open(os.path.join(out_dir, "embodiment_id.json"), "w") as f:
        json.dump({EMBODIMENT: 0}, f, indent=1)
    with open(os.path.join(out_dir, "processor_config.json"), "w") as f:
        json.dump({"processor_class": "Gr00tN1d6Processor",
                   "processor_kwargs": {"max_state_dim": d["state_dim"], "max_action_dim": d["action_dim"],
                                        "max_action_horizon": d["horizon"], "use_percentiles": False,
                                        "clip_outliers": True}}, f, indent=1)


def load_checkpoint(ckpt_dir):
    """The policy a checkpoint folder written by save_checkpoint holds (spatial if it has the MLP)."""
    cfg = json.load(open(os.path.join(ckpt_dir, "config.json")))
    t = open_safetensors(os.path.join(ckpt_dir, "model.safetensors"))
    W = {k[len("action_head."):]: torch.from_numpy(np.array(v[2]).reshape(v[1]).astype(np.float32))
         for k, v in t.items()}
    dc = cfg["diffusion_model_cfg"]
    dims = dict(DEFAULT_DIMS, hidden=cfg["input_embedding_dim"], heads=dc["num_attention_heads"],
                head_dim=dc["attention_head_dim"], vl=cfg["backbone_embedding_dim"], layers=dc["num_layers"],
                out=dc["output_dim"], state_dim=cfg["max_state_dim"], action_dim=cfg["max_action_dim"],
                embodiments=cfg["max_num_embodiments"], horizon=cfg["action_horizon"],
                steps=cfg["num_inference_timesteps"], ffn=W["model.transformer_blocks.0.ff.net.0.proj.weight"].shape[0],
                state_hidden=W["state_encoder.layer1.W"].shape[2], decoder_hidden=W["action_decoder.layer1.W"].shape[2],
                timestep_in=W["model.timestep_encoder.timestep_embedder.linear_1.weight"].shape[1],
                max_pos=W["position_embedding.weight"].shape[0])
    spatial = "spatial_mlp.fc1.weight" in W
    if spatial:
        dims["spatial_hidden"] = W["spatial_mlp.fc1.weight"].shape[0]
    model = Gr00tPolicy(dims, spatial=spatial)
    model.load_state_dict(W, strict=True)
    stats = json.load(open(os.path.join(ckpt_dir, "statistics.json")))[EMBODIMENT]
    return model.eval(), stats


def unnormalize(y, st):
    """The inverse of the min-max normalisation, after clipping to [-1, 1] (the runtime's rule)."""
    lo, hi = np.array(st["min"], np.float64), np.array(st["max"], np.float64)
    return (np.clip(y, -1, 1) + 1) / 2 * (hi - lo) + lo
