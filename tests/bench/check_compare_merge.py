#!/usr/bin/python3
"""bench/compare_report.py against reports of known content: two interleaved rounds of pointact-bench and
of the PyTorch peer, with two int8 engines and two fp32 settings. The comparison must use the median of
the rounds, the lowest floor of any round, and the fastest PyTorch configuration of each precision, and
name that configuration; a missed floor target must be explained part by part from the profile.

  /usr/bin/python3 tests/bench/check_compare_merge.py bench/compare_report.py WORK_DIR
"""
import json
import os
import subprocess
import sys


def machine(int8_peak, dram):
    return dict(cpu="test CPU", cpus=2, isa="avx2", per_threads=[
        dict(threads=2, int8_peak_gmacs=int8_peak, fp32_peak_gmacs=50.0, dram_read_gbs=dram,
             dram_read_method="streaming loads", dram_read_gbs_probes=[dram])])


def head_row(p50):
    # 4 int8 GMAC + 0.5 fp32 GMAC + 2.7 GB: with round 1's figures (100, 50, 40) the floor is 67.5 ms
    # (memory), with round 2's (80, 50, 60) 60 ms (compute); with the best of each, 50 ms.
    return dict(horizon=16, precision="int8", threads=2, kv_cache="cold", chunks=3, p50_ms=p50, p90_ms=p50,
                int8_gmac=4.0, fp32_gmac=0.5, weight_gb_streamed=2.7, floor_ms=0, floor_compute_ms=0,
                floor_memory_ms=0, bound="compute", ratio_to_floor=0)


def profile():
    # Round 2 only: 130 ms per profiled chunk. With the best figures (100 int8, 50 fp32 GMAC/s, 60 GB/s):
    # the feed-forward's floor 40 ms (compute), measured 70; the attention's 10 ms (fp32 compute),
    # measured 25; the weight-only part's 2.4 GB stream in 40 ms (memory), measured 30 (faster than its
    # floor on purpose, as after a probe that under-read: a negative line, sorted last); the norms no
    # floor, measured 4; 1 ms between ops. The parts' floors add to 90 against the chunk's 50, so 40 ms
    # of the 80 ms distance are phases that cannot overlap.
    part = lambda work, ms, i8, f32, gb, kv: dict(work=work, ms_per_chunk=ms, calls_per_chunk=1, int8_gmac_per_chunk=i8,
                                                  fp32_gmac_per_chunk=f32, weight_gb_per_chunk=gb, kv_gb_per_chunk=kv)
    return dict(chunks=3, ms_per_chunk=130.0, parts=[
        part("feed-forward", 70.0, 4.0, 0.0, 0.3, 0.0), part("attention", 25.0, 0.0, 0.5, 0.0, 0.0),
        part("weight-only", 30.0, 0.0, 0.0, 2.4, 0.0), part("norms", 4.0, 0.0, 0.0, 0.0, 0.0),
        dict(part("not run", 0.0, 0.0, 0.0, 0.0, 0.0), calls_per_chunk=0)])


def peer_row(name, p50, threads):
    return dict(horizon=16, precision=name, threads=threads, chunks=3, p50_ms=p50, min_ms=p50, max_ms=p50)


def main():
    script, work = sys.argv[1], sys.argv[2]
    os.makedirs(work, exist_ok=True)
    for f in os.listdir(work):
        os.remove(os.path.join(work, f))
    rounds = [  # (pointact p50, int8 peak, dram, peer rows on 2 threads, on 1 thread)
        (100.0, 100.0, 40.0, [("fp32-eager", 900.0), ("fp32-jit-frozen", 800.0), ("int8-dynamic (qnnpack)", 7000.0),
                              ("int8-dynamic (onednn)", 1000.0)], [("fp32-eager", 750.0)]),
        (140.0, 80.0, 60.0, [("fp32-eager", 1100.0), ("fp32-jit-frozen", 600.0), ("int8-dynamic (qnnpack)", 6000.0),
                             ("int8-dynamic (onednn)", 1200.0)], [("fp32-eager", 650.0)]),
    ]
    for i, (p50, peak, dram, peers2, peers1) in enumerate(rounds, 1):
        with open(os.path.join(work, "head-r%d.json" % i), "w") as f:
            row = head_row(p50)
            if i == 2:
                row["profile"] = profile()
            json.dump(dict(report="pointact-bench head", machine=machine(peak, dram), head=[row]), f)
        for t, peers in ((2, peers2), (1, peers1)):
            with open(os.path.join(work, "peer-r%d-t%d.json" % (i, t)), "w") as f:
                json.dump(dict(torch_version="test", blas="test", quantized_engines=["qnnpack", "onednn"],
                               kv_cache="cold", peer=[peer_row(n, v, t) for n, v in peers] +
                               [dict(horizon=16, precision="int8-dynamic (qnnpack) jit-frozen", skipped="test: no")]), f)
    subprocess.run(["/usr/bin/python3", script, work], check=True, stdout=subprocess.DEVNULL)
    out = json.load(open(os.path.join(work, "compare.json")))
    row = next(r for r in out["comparison"] if r["horizon"] == 16 and r["threads"] == 2)
    fails = []

    def expect(what, got, want):
        if isinstance(want, float) and isinstance(got, (int, float)) and abs(got - want) <= 1e-9 * max(1.0, abs(want)):
            return
        if got != want:
            fails.append("%s: got %r, want %r" % (what, got, want))

    expect("pointact p50 is the median of the rounds", row.get("pointact_int8_cold_p50_ms"), 120.0)
    expect("the floor uses the best figure of every round", row.get("floor_int8_cold_ms"), 50.0)
    expect("measured / floor uses both", row.get("ratio_to_floor_int8_cold"), 2.4)
    expect("fastest PyTorch int8 configuration", row.get("torch_int8_best_config"), "int8-dynamic (onednn), 2 threads")
    expect("its p50 is the median of its rounds", row.get("torch_int8_best_p50_ms"), 1100.0)
    expect("fastest PyTorch fp32 configuration (fewer threads count)", row.get("torch_fp32_best_config"),
           "fp32-eager, 1 thread")
    expect("its p50", row.get("torch_fp32_best_p50_ms"), 700.0)
    expect("speed-up against the fastest int8", row.get("speedup_pointact_int8_vs_torch_int8_best"), 1100.0 / 120.0)
    merged = next(r for r in out["head"] if r["precision"] == "int8")
    if not (merged["p50_ms_min"] <= merged["p50_ms"] <= merged["p50_ms_max"]) or "p90_ms" in merged:
        fails.append("merged row: p50 outside its rounds' range, or an unmerged percentile kept")
    per = out["machine"]["per_threads"][0]
    expect("DRAM read is the best probe", per["dram_read_gbs"], 60.0)
    expect("every probe is listed", per["dram_read_gbs_probes"], [40.0, 60.0])
    # The 2-thread floor target is missed (2.4x): explained from round 2's profile, each part against its
    # own floor from the best figures, the lines adding up to the profiled chunk's distance.
    miss = next(t for t in out["targets"] if t["target"].startswith("H16 int8 2 threads, K/V cold"))
    why = miss.get("why") or {}
    expect("a missed floor target is explained", miss["met"] is False and bool(why), True)
    parts = {p["work"]: p for p in why.get("parts", [])}
    expect("the distance is the profiled chunk's", why.get("distance_ms"), 80.0)
    expect("feed-forward floor", parts.get("feed-forward", {}).get("floor_ms"), 40.0)
    expect("attention above its floor", parts.get("attention", {}).get("above_floor_ms"), 15.0)
    expect("weight-only part bound", parts.get("weight-only", {}).get("bound"), "memory")
    expect("weight-only floor", parts.get("weight-only", {}).get("floor_ms"), 40.0)
    expect("between ops", parts.get("between ops (loop, clock reads)", {}).get("above_floor_ms"), 1.0)
    overlap = next((p for p in why.get("parts", []) if p["work"].startswith("phases that cannot overlap")), {})
    expect("phases that cannot overlap", overlap.get("above_floor_ms"), 40.0)
    expect("a part that did not run is left out", "not run" in parts, False)
    expect("the lines add up to the distance", sum(p["above_floor_ms"] for p in why.get("parts", [])), 80.0)
    expect("largest first", [p["above_floor_ms"] for p in why.get("parts", [])],
           sorted((p["above_floor_ms"] for p in why.get("parts", [])), reverse=True))
    md = open(os.path.join(work, "compare.md")).read()
    if "Where the distance goes" not in md or "| feed-forward | 70.00 | 40.00 (compute) | 1.75 | 30.00 | 38 % |" not in md:
        fails.append("compare.md does not explain the miss part by part")
    if "not run: test: no" not in md:
        fails.append("a configuration the peer could not run is not listed with its reason")
    for f in fails:
        print("FAIL: " + f)
    if fails:
        return 1
    print("compare_report: medians, lowest floor, fastest peer configuration per precision: ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
