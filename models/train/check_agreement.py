#!/usr/bin/python3
"""Agreement of the trained PyTorch policy and pointact on recorded steps (issue 13, item 7):

- the chunk of `pointact-convert run` (fp32 device model) equals the PyTorch model's chunk on the same
  inputs (state, VL tokens, masks, d, noise) to --tolerance relative (Frobenius);
- the runtime's unnormalised actions (--unnormalise: the device model's statistics inverted) equal the
  trainer's unnormalisation of its own chunk, in the same 7-D layout (dx dy dz rx ry rz gripper).

  check_agreement.py --checkpoint CKPT --model MODEL.safetensors --data DIR --convert BIN [--steps 4]
      [--tolerance 1e-4] [--work DIR]
"""
import argparse
import os
import subprocess
import sys
import tempfile

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gr00t_policy import load_checkpoint, open_safetensors, unnormalize, write_safetensors  # noqa: E402
from train import load_dataset, normalize  # noqa: E402



def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("--model", required=True, help="the checkpoint converted to an fp32 device model")
    ap.add_argument("--data", required=True)
    ap.add_argument("--convert", required=True, help="pointact-convert binary")
    ap.add_argument("--steps", type=int, default=4)
    ap.add_argument("--tolerance", type=float, default=1e-4)
    ap.add_argument("--work", default=None)
    args = ap.parse_args()
    model, stats = load_checkpoint(args.checkpoint)
    _, ds = load_dataset(args.data)
    work = args.work or tempfile.mkdtemp(prefix="pointact-agree-")
    n = ds["state"].shape[0]
    rng = np.random.default_rng(5)
    worst_chunk = worst_unnorm = 0.0
    for k, i in enumerate(np.linspace(0, n - 1, args.steps).astype(int)):
        f = ds["vl_frame"][i]
        att = ds["attention_mask"][f]
        L = int(att.sum())  # the tokens a backbone sends: the padding of the dataset is not on the wire
        state = normalize(ds["state"][i], stats["state"]["eef"])
        vl = ds["vl"][f][:L]
        img = ds["image_mask"][f][:L]
        noise = rng.standard_normal((model.d["horizon"], model.d["action_dim"])).astype(np.float32)
        disp = ds["displacement"][i]
        inp = os.path.join(work, "in_%d.safetensors" % k)
        out = os.path.join(work, "out_%d.safetensors" % k)
        write_safetensors(inp, [("state", state), ("vl_features", vl), ("image_mask", img.astype(np.int8)),
                                ("attention_mask", np.ones(L, np.int8)), ("noise", noise), ("displacement", disp)],
                          "f32")
        subprocess.run([args.convert, "run", "--model", args.model, "--inputs", inp, "--out", out, "--unnormalise"],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        got = open_safetensors(out)
        chunk = np.array(got["action_chunk"][2]).reshape(got["action_chunk"][1]).astype(np.float64)
        unn = np.array(got["action_chunk_unnormalised"][2]).reshape(got["action_chunk_unnormalised"][1])
        want = model.sample(torch.from_numpy(state)[None], torch.from_numpy(vl)[None], torch.from_numpy(img != 0)[None],
                            torch.ones(1, L, dtype=torch.bool), torch.from_numpy(disp)[None],
                            torch.from_numpy(noise)[None])[0].double().numpy()
        err = np.linalg.norm(chunk - want) / np.linalg.norm(want)
        want_unn = unnormalize(want, stats["action"]["eef"])
        err_unn = np.linalg.norm(unn - want_unn) / max(np.linalg.norm(want_unn), 1e-12)
        worst_chunk, worst_unnorm = max(worst_chunk, err), max(worst_unnorm, err_unn)
        print("step %d (episode %d, subgoal %d, |d| = %.3f m): chunk relative error %.2e, unnormalised %.2e"
              % (i, ds["episode_index"][i], ds["subgoal"][i], np.linalg.norm(disp), err, err_unn))
    ok = worst_chunk <= args.tolerance and worst_unnorm <= args.tolerance
    print("agreement: worst chunk error %.2e, worst unnormalised error %.2e (tolerance %.0e): %s"
          % (worst_chunk, worst_unnorm, args.tolerance, "ok" if ok else "FAILED"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
