#!/usr/bin/python3
"""bench/compare_report.py against reports of known content: two interleaved rounds of pointact-bench and
of the PyTorch peer, with two int8 engines and two fp32 settings. The comparison must use the median of
the rounds, the lowest floor of any round, and the fastest PyTorch configuration of each precision, and
name that configuration.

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
            json.dump(dict(report="pointact-bench head", machine=machine(peak, dram), head=[head_row(p50)]), f)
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
    md = open(os.path.join(work, "compare.md")).read()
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
