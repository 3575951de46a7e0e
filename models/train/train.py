#!/usr/bin/python3
"""Trains the demo policy: a scaled-down GR00T N1.6 head (gr00t_policy.py) on the rig's expert
demonstrations (`pointact-rig collect`), and writes a checkpoint folder pointact-convert reads.

  /usr/bin/python3 models/train/train.py --data DIR --out CKPT --variant baseline|spatial
      [--steps 10000] [--batch 64] [--lr 3e-4] [--seed 0] [--threads 1] [--log-every 200]

Variants (same data, seed and step count): baseline (no spatial MLP) and spatial (the paper's
2-layer ReLU MLP on d = p_active − p_gripper, zero-initialised second layer, added to the timestep
embedding at every AdaLN consumer). AdamW, linear warm-up then cosine decay, gradient clipping at 1.
Deterministic for a seed on one thread. Normalisation (statistics.json) is GR00T's min-max to [-1, 1]
of the dataset's states and action labels.
"""
import argparse
import json
import os
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gr00t_policy import DEFAULT_DIMS, Gr00tPolicy, open_safetensors, save_checkpoint  # noqa: E402


def load_dataset(data_dir):
    """The collected steps as tensors: normalised later, once the statistics are known."""
    meta = json.load(open(os.path.join(data_dir, "meta.json")))
    t = open_safetensors(os.path.join(data_dir, "data.safetensors"))

    def get(name, dtype=np.float32):
        _, shape, raw = t[name]
        return np.array(raw).reshape(shape).astype(dtype)

    return meta, dict(state=get("observation.state"), action=get("action"), displacement=get("displacement"),
                      subgoal=get("subgoal", np.int64),
                      vl_frame=get("vl_frame", np.int64), vl=get("vl_features"),
                      image_mask=get("image_mask", np.int8) != 0, attention_mask=get("attention_mask", np.int8) != 0,
                      episode_index=get("episode_index", np.int64))


def min_max(a):
    a = a.reshape(-1, a.shape[-1])
    lo, hi = a.min(0), a.max(0)
    return {"min": lo.tolist(), "max": hi.tolist(), "mean": a.mean(0).tolist(), "std": a.std(0).tolist()}


def normalize(x, st):
    """GR00T's min-max to [-1, 1] with clipping; a constant dimension maps to 0 (as the runtime does)."""
    lo, hi = np.array(st["min"], np.float32), np.array(st["max"], np.float32)
    span = hi - lo
    y = np.where(span > 0, 2 * (x - lo) / np.where(span > 0, span, 1) - 1, 0)
    return np.clip(y, -1, 1).astype(np.float32)


def statistics(ds):
    return {"state": {"eef": min_max(ds["state"])}, "action": {"eef": min_max(ds["action"])}}


def progress(step, total, loss, t0):
    done = step / total
    bar = "#" * int(30 * done) + "." * (30 - int(30 * done))
    el = time.time() - t0
    eta = el / max(done, 1e-9) - el
    sys.stdout.write("\r[%s] %6d/%d  loss %.4f  %.0f s elapsed, %.0f s left " % (bar, step, total, loss, el, eta))
    sys.stdout.flush()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True, help="folder written by `pointact-rig collect`")
    ap.add_argument("--out", required=True, help="checkpoint folder to write")
    ap.add_argument("--variant", choices=["baseline", "spatial"], required=True)
    ap.add_argument("--steps", type=int, default=10000)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--lr", type=float, default=3e-4)
    ap.add_argument("--weight-decay", type=float, default=1e-5)
    ap.add_argument("--warmup", type=float, default=0.05, help="fraction of the steps")
    ap.add_argument("--spatial-lr-scale", type=float, default=10.0,
                    help="learning rate of the spatial MLP relative to --lr")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--log-every", type=int, default=200)
    args = ap.parse_args()
    if args.steps < 1 or args.batch < 1:
        ap.error("--steps and --batch must be positive")
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    torch.use_deterministic_algorithms(True)
    meta, ds = load_dataset(args.data)
    horizon = int(meta["horizon"])
    stats = statistics(ds)
    state = torch.from_numpy(normalize(ds["state"], stats["state"]["eef"]))
    action = torch.from_numpy(normalize(ds["action"], stats["action"]["eef"]))
    disp = torch.from_numpy(ds["displacement"])
    vl = torch.from_numpy(ds["vl"])
    img = torch.from_numpy(ds["image_mask"])
    att = torch.from_numpy(ds["attention_mask"])
    frame = torch.from_numpy(ds["vl_frame"])
    n = state.shape[0]
    dims = dict(DEFAULT_DIMS, horizon=horizon, vl=int(vl.shape[-1]))
    model = Gr00tPolicy(dims, spatial=args.variant == "spatial")
    params = sum(p.numel() for p in model.parameters())
    print("train: %s, %d steps of %d episodes (%d distinct VL frames of %d tokens), horizon %d; %d parameters; "
          "%d steps of batch %d, lr %g, seed %d, %d thread(s)" % (
              args.variant, n, meta["total_episodes"], vl.shape[0], vl.shape[1], horizon, params, args.steps,
              args.batch, args.lr, args.seed, args.threads))
    spatial = [p for n, p in model.named_parameters() if n.startswith("spatial_mlp.")]
    rest = [p for n, p in model.named_parameters() if not n.startswith("spatial_mlp.")]
    groups = [{"params": rest}]
    if spatial:
        groups.append({"params": spatial, "lr": args.lr * args.spatial_lr_scale})
    opt = torch.optim.AdamW(groups, lr=args.lr, weight_decay=args.weight_decay)
    warm = max(1, int(args.warmup * args.steps))

    def lr_at(step):
        if step < warm:
            return (step + 1) / warm
        return 0.5 * (1 + np.cos(np.pi * (step - warm) / max(1, args.steps - warm)))

    sched = torch.optim.lr_scheduler.LambdaLR(opt, lr_at)
    gen = torch.Generator().manual_seed(args.seed + 1)
    t0, running, history = time.time(), None, []
    for step in range(args.steps):
        idx = torch.randint(0, n, (args.batch,), generator=gen)
        f = frame[idx]
        batch = dict(state=state[idx], action=action[idx], displacement=disp[idx], vl=vl[f], image_mask=img[f],
                     attention_mask=att[f])
        loss = model.loss(batch, gen)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        opt.step()
        sched.step()
        running = loss.item() if running is None else 0.98 * running + 0.02 * loss.item()
        if (step + 1) % args.log_every == 0 or step + 1 == args.steps:
            progress(step + 1, args.steps, running, t0)
            history.append([step + 1, running])
    print()
    elapsed = time.time() - t0
    train_config = dict(vars(args), parameters=params, elapsed_s=round(elapsed, 1), dims=dims,
                        data=dict(episodes=meta["total_episodes"], steps=n, condition=meta["condition"],
                                  seed=meta["seed"], tasks=meta["tasks"]),
                        loss_history=history)
    save_checkpoint(model, args.out, {"state": stats["state"], "action": stats["action"]})
    with open(os.path.join(args.out, "train_config.json"), "w") as fo:
        json.dump(train_config, fo, indent=1)
    print("train: wrote %s (%s, final loss %.4f, %.0f s)" % (args.out, args.variant, running, elapsed))
    return 0


if __name__ == "__main__":
    sys.exit(main())
