#!/usr/bin/python3
"""Checks pointact-bench's JSON reports for completeness and internal consistency: every requested
configuration present, percentiles ordered, each floor recomputed from the report's own MAC and byte
counts and its machine figures, plans equal to weights + arena. Timing values are never judged.

  check_bench_reports.py head HEAD.json --threads 1,2 --precisions int8,fp32 --chunks N
  check_bench_reports.py pipeline PIPELINE.json --threads 1,2
  check_bench_reports.py memory MEMORY.json
"""
import json
import math
import sys


def close(a, b, rel=1e-4):
    return abs(a - b) <= rel * max(abs(a), abs(b), 1e-12)


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def check_machine(m):
    for k in ("cpu", "cpus", "isa", "per_threads"):
        if k not in m:
            fail("machine lacks %s" % k)
    per = {p["threads"]: p for p in m["per_threads"]}
    for t, p in per.items():
        for k in ("int8_peak_gmacs", "fp32_peak_gmacs", "dram_read_gbs"):
            if p[k] is None or not p[k] > 0:
                fail("machine figure %s for %d threads is %r" % (k, t, p[k]))
        # The core-to-core handoff: probed before and after the timed work on 2+ threads, never on one.
        probes = p.get("core_to_core_ns_probes")
        if t >= 2 and not (probes and len(probes) == len(p["dram_read_gbs_probes"]) and
                           all(v is not None and math.isfinite(v) and v > 0 for v in probes)):
            fail("core-to-core handoff for %d threads is %r" % (t, probes))
        if t == 1 and probes is not None:
            fail("a core-to-core handoff on 1 thread: %r" % probes)
    return per


def main():
    kind, path = sys.argv[1], sys.argv[2]
    args = dict(zip(sys.argv[3::2], sys.argv[4::2]))
    r = json.load(open(path))
    threads = [int(t) for t in args.get("--threads", "1").split(",")]
    if kind == "head":
        per = check_machine(r["machine"])
        precisions = args["--precisions"].split(",")
        want = {(p, t, kv) for p in precisions for t in threads for kv in ("cold", "warm")}
        got = {(x["precision"], x["threads"], x["kv_cache"]) for x in r["head"]}
        if want != got:
            fail("configurations %s, expected %s" % (sorted(got), sorted(want)))
        for x in r["head"]:
            name = "%s/%dt/%s" % (x["precision"], x["threads"], x["kv_cache"])
            if x["chunks"] != int(args["--chunks"]):
                fail("%s: %d chunks" % (name, x["chunks"]))
            if not (0 < x["min_ms"] <= x["p50_ms"] <= x["p90_ms"] <= x["p99_ms"] <= x["max_ms"]):
                fail("%s: percentiles out of order" % name)
            ms = x["chunk_ms"]
            # Nearest rank, as the report computes it.
            if len(ms) != x["chunks"] or None in ms or not close(sorted(ms)[math.ceil(0.5 * len(ms)) - 1],
                                                                  x["p50_ms"]):
                fail("%s: chunk_ms %r do not give p50 %.4g" % (name, ms, x["p50_ms"]))
            handoff = x.get("core_to_core_ns_before_each_chunk")
            if x["threads"] >= 2 and not (handoff and len(handoff) == len(ms) and
                                          all(v is not None and math.isfinite(v) and v > 0 for v in handoff)):
                fail("%s: handoff before each chunk %r" % (name, handoff))
            if x["threads"] == 1 and handoff is not None:
                fail("%s: a handoff probe on 1 thread" % name)
            m = per[x["threads"]]
            compute = x["int8_gmac"] * 1e3 / m["int8_peak_gmacs"] + x["fp32_gmac"] * 1e3 / m["fp32_peak_gmacs"]
            # The memory floor streams the weights and the K/V the attention reads.
            memory = (x["weight_gb_streamed"] + x["kv_gb_read"]) * 1e3 / m["dram_read_gbs"]
            if not close(compute, x["floor_compute_ms"], 1e-3) or not close(memory, x["floor_memory_ms"], 1e-3):
                fail("%s: floors %.4g / %.4g, recomputed %.4g / %.4g" % (name, x["floor_compute_ms"],
                                                                        x["floor_memory_ms"], compute, memory))
            if not close(x["floor_ms"], max(compute, memory), 1e-3):
                fail("%s: floor is not the max of its parts" % name)
            if x["bound"] != ("compute" if compute >= memory else "memory"):
                fail("%s: bound says %s" % (name, x["bound"]))
            if not close(x["ratio_to_floor"], x["p50_ms"] / x["floor_ms"], 1e-3):
                fail("%s: ratio is not p50 / floor" % name)
            prof = x.get("profile")
            if "--profile" in args:
                # Every profiled chunk's work, part by part, adds up to the row's counts (the same call), and
                # each part's floors are its work against the same figures.
                if not prof or prof["chunks"] != int(args["--profile"]):
                    fail("%s: no profile of %s chunks" % (name, args["--profile"]))
                sums = [sum(p[k] for p in prof["parts"]) for k in ("int8_gmac_per_chunk", "fp32_gmac_per_chunk",
                                                                   "weight_gb_per_chunk", "kv_gb_per_chunk")]
                for got, k in zip(sums, ("int8_gmac", "fp32_gmac", "weight_gb_streamed", "kv_gb_read")):
                    if not close(got, x[k], 1e-4):  # the report prints 6 digits
                        fail("%s: the profile's parts add up to %.6g %s, the row counts %.6g" % (name, got, k, x[k]))
                for p in prof["parts"]:
                    pc = p["int8_gmac_per_chunk"] * 1e3 / m["int8_peak_gmacs"] + \
                        p["fp32_gmac_per_chunk"] * 1e3 / m["fp32_peak_gmacs"]
                    pm = (p["weight_gb_per_chunk"] + p["kv_gb_per_chunk"]) * 1e3 / m["dram_read_gbs"]
                    if not close(pc, p["floor_compute_ms"], 1e-3) or not close(pm, p["floor_memory_ms"], 1e-3):
                        fail("%s / %s: floors %.4g / %.4g, recomputed %.4g / %.4g" % (
                            name, p["work"], p["floor_compute_ms"], p["floor_memory_ms"], pc, pm))
                if not sum(p["ms_per_chunk"] for p in prof["parts"]) <= prof["ms_per_chunk"] * (1 + 1e-4):  # 6 digits
                    fail("%s: the parts take longer than the chunk" % name)
            elif prof is not None:
                fail("%s: a profile nobody asked for" % name)
            if (x["precision"] == "fp32") != (x["int8_gmac"] == 0):
                fail("%s: int8 MACs %.3g" % (name, x["int8_gmac"]))
        for p in precisions:
            cold = next(x for x in r["head"] if x["precision"] == p and x["kv_cache"] == "cold")
            warm = next(x for x in r["head"] if x["precision"] == p and x["kv_cache"] == "warm")
            if not cold["int8_gmac"] + cold["fp32_gmac"] > warm["int8_gmac"] + warm["fp32_gmac"]:
                fail("%s: a cold call must count the cross-attention K/V work" % p)
    elif kind == "pipeline":
        check_machine(r["machine"])
        got = sorted(x["threads"] for x in r["pipeline"])
        if got != sorted(threads):
            fail("pipeline threads %s" % got)
        for x in r["pipeline"]:
            for k in ("tick_us", "checks_us", "grounding_us", "head_us", "output_us", "spatial_path_us"):
                s = x[k]
                if not (s["n"] > 0 and 0 <= s["min"] <= s["p50"] <= s["p90"] <= s["p99"] <= s["max"]):
                    fail("%s: bad summary %r" % (k, s))
            if not x["tick_us"]["min"] >= x["head_us"]["min"]:
                fail("a tick is shorter than its head stage")
            if not x["grounding_us"]["p50"] > 0:
                fail("the grounding stage (lift) took no time: it did not run")
    elif kind == "memory":
        for k in ("cpu", "isa"):
            if k not in r["machine"]:
                fail("machine lacks %s" % k)
        if not r["memory"]:
            fail("no rows")
        for x in r["memory"]:
            if not close(x["plan_mb"], x["weights_mb"] + x["arena_mb"]):
                fail("plan is not weights + arena")
            if not (x["weights_mb"] > 0 and x["arena_mb"] > 0 and math.isfinite(x["growth_over_plan"])):
                fail("bad row %r" % x)
            if not x["peak_rss_mb"] >= x["rss_anon_after_run_mb"]:
                fail("peak RSS below the resident set")
    else:
        fail("unknown report kind %s" % kind)
    print("ok: %s report %s is complete and consistent" % (kind, path))
    return 0


if __name__ == "__main__":
    sys.exit(main())
