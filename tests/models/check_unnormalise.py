#!/usr/bin/python3
"""Checks action_chunk_unnormalised against statistics.json's min/max, computed here independently:
(clip(x, -1, 1) + 1) / 2 * (max - min) + min per action dimension, keys in file order.
With --same-chunk-as OTHER also checks that both files' normalised chunks are bit-identical.
  check_unnormalise.py OUT.safetensors statistics.json TAG [--same-chunk-as OTHER.safetensors]"""
import json
import sys

import numpy as np

sys.path.insert(0, __file__.rsplit("/", 1)[0])
import reference_head as r  # noqa: E402  (the reference's safetensors reader)

out = r.read_safetensors(sys.argv[1])
stats = json.load(open(sys.argv[2]))[sys.argv[3]]["action"]
lo = np.concatenate([np.array(v["min"], float) for v in stats.values()])
hi = np.concatenate([np.array(v["max"], float) for v in stats.values()])
x = out["action_chunk"][:, : lo.size]
want = (np.clip(x, -1, 1) + 1) / 2 * (hi - lo) + lo
got = out["action_chunk_unnormalised"]
err = np.abs(got - want).max()
print("unnormalised chunk %s: max abs error %.2e" % (got.shape, err))
ok = got.shape == want.shape and err < 1e-6
if len(sys.argv) > 5 and sys.argv[4] == "--same-chunk-as":
    same = bool((r.read_safetensors(sys.argv[5])["action_chunk"] == out["action_chunk"]).all())
    print("normalised chunk bit-identical to %s: %s" % (sys.argv[5], same))
    ok = ok and same
sys.exit(0 if ok else 1)
