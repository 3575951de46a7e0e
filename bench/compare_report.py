#!/usr/bin/python3
"""Merges pointact-bench's head / pipeline / memory reports and the PyTorch peer's into one JSON and one
markdown summary, side by side per (horizon, threads), and checks the issue's targets (printed, never
asserted: a miss is reported with the ratio reached).

  /usr/bin/python3 bench/compare_report.py RESULTS_DIR   (reads head.json, pipeline.json, memory.json, peer*.json)
"""
import json
import os
import sys


def load(d, name):
    p = os.path.join(d, name)
    return json.load(open(p)) if os.path.exists(p) else None


def main():
    d = sys.argv[1]
    head, pipe, mem = (load(d, n) for n in ("head.json", "pipeline.json", "memory.json"))
    # The peer runs once per thread count (peer-t1.json, peer-t2.json): merged into one report here.
    peer = None
    for name in sorted(f for f in os.listdir(d) if f.startswith("peer") and f.endswith(".json")):
        part = load(d, name)
        if peer is None:
            peer = part
        else:
            peer["peer"] += part["peer"]
    if head is None:
        print("compare_report: %s/head.json missing" % d, file=sys.stderr)
        return 1
    m = head["machine"]
    rows = []
    key = lambda r: (r["horizon"], r["threads"])
    peer_rows = [r for r in (peer or {}).get("peer", []) if "p50_ms" in r]
    for h, t in sorted({key(r) for r in head["head"]}):
        def pa(prec, kv):
            for r in head["head"]:
                if key(r) == (h, t) and r["precision"] == prec and r["kv_cache"] == kv:
                    return r
            return None

        def pt(prefix):
            for r in peer_rows:
                if key(r) == (h, t) and r["precision"].startswith(prefix):
                    return r
            return None

        row = dict(horizon=h, threads=t)
        for prec in ("int8", "fp32"):
            for kv in ("cold", "warm"):
                r = pa(prec, kv)
                if r:
                    row["pointact_%s_%s_p50_ms" % (prec, kv)] = r["p50_ms"]
                    row["floor_%s_%s_ms" % (prec, kv)] = r["floor_ms"]
                    row["ratio_to_floor_%s_%s" % (prec, kv)] = r["ratio_to_floor"]
        for prefix, name in (("fp32", "torch_fp32_eager"), ("int8", "torch_int8_dynamic")):
            r = pt(prefix)
            if r:
                row[name + "_p50_ms"] = r["p50_ms"]
                if "pointact_int8_cold_p50_ms" in row:
                    # Same work: the peer computes the cross-attention K/V once per call, as pointact's cold case.
                    row["speedup_pointact_int8_vs_" + name] = r["p50_ms"] / row["pointact_int8_cold_p50_ms"]
                if "pointact_fp32_cold_p50_ms" in row:
                    row["speedup_pointact_fp32_vs_" + name] = r["p50_ms"] / row["pointact_fp32_cold_p50_ms"]
        rows.append(row)

    targets = []
    def target(name, value, ok, detail):
        targets.append(dict(target=name, value=value, met=bool(ok) if value is not None else None, detail=detail))

    t16 = next((r for r in rows if r["horizon"] == 16 and r["threads"] == 2), None)
    if t16:
        for kv in ("cold", "warm"):
            v = t16.get("ratio_to_floor_int8_%s" % kv)
            target("H16 int8 2 threads, K/V %s: latency <= 2x floor" % kv, v, v is not None and v <= 2.0,
                   "measured / floor = %.2f" % v if v is not None else "not measured")
        v = t16.get("speedup_pointact_int8_vs_torch_fp32_eager")
        target("H16 int8 2 threads: >= 5x faster than PyTorch fp32 eager", v, v is not None and v >= 5.0,
               "%.1fx" % v if v is not None else "peer not run")
        v = t16.get("speedup_pointact_int8_vs_torch_int8_dynamic")
        target("H16 int8 2 threads: faster than PyTorch dynamic int8", v, v is not None and v > 1.0,
               "%.1fx" % v if v is not None else "peer int8 not run")
    if pipe:
        sp = [p for p in pipe["pipeline"] if p["horizon"] == 16 and p["precision"] == "int8" and p["threads"] == 2]
        v = sp[0]["spatial_path_us"]["p50"] if sp else None
        target("spatial path (lift + d + MLP) <= 50 us", v, v is not None and v <= 50.0,
               "%.1f us p50" % v if v is not None else "not measured")

    out = dict(report="bench/compare.sh", machine=m, comparison=rows, targets=targets, head=head["head"],
               peer=peer, pipeline=pipe["pipeline"] if pipe else None, memory=mem["memory"] if mem else None)
    with open(os.path.join(d, "compare.json"), "w") as f:
        json.dump(out, f, indent=1)

    per = {p["threads"]: p for p in m["per_threads"]}
    md = ["Machine: %s, %d CPUs, ISA %s; %s." % (m["cpu"], m["cpus"], m["isa"], "; ".join(
        "%d thread(s): int8 peak %.0f GMAC/s, fp32 peak %.0f GMAC/s, DRAM read %.1f GB/s" % (
            t, p["int8_peak_gmacs"], p["fp32_peak_gmacs"], p["dram_read_gbs"]) for t, p in sorted(per.items()))), ""]
    if peer:
        md.append("PyTorch %s, BLAS %s, quantised engine %s, K/V %s." % (
            peer["torch_version"], peer.get("blas", "?"), peer.get("quantized_engine"), peer["kv_cache"]))
        md.append("")
    f = lambda r, k, fmt="%.0f": (fmt % r[k]) if r.get(k) is not None else "–"
    md.append("| H | threads | pointact int8 cold / warm ms | floor int8 cold / warm ms | measured / floor | pointact fp32 "
              "cold / warm ms | PyTorch fp32 ms | PyTorch int8 ms | int8 speedup vs PyTorch fp32 / int8 |")
    md.append("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        md.append("| %d | %d | %s / %s | %s / %s | %s / %s | %s / %s | %s | %s | %s / %s |" % (
            r["horizon"], r["threads"], f(r, "pointact_int8_cold_p50_ms"), f(r, "pointact_int8_warm_p50_ms"),
            f(r, "floor_int8_cold_ms"), f(r, "floor_int8_warm_ms"), f(r, "ratio_to_floor_int8_cold", "%.2f"),
            f(r, "ratio_to_floor_int8_warm", "%.2f"), f(r, "pointact_fp32_cold_p50_ms"), f(r, "pointact_fp32_warm_p50_ms"),
            f(r, "torch_fp32_eager_p50_ms"), f(r, "torch_int8_dynamic_p50_ms"),
            f(r, "speedup_pointact_int8_vs_torch_fp32_eager", "%.1fx"),
            f(r, "speedup_pointact_int8_vs_torch_int8_dynamic", "%.1fx")))
    md.append("")
    if peer_rows:
        errs = ["H %d %s %dt: pointact %s" % (r["horizon"], r["precision"], r["threads"], ", ".join(
            "%s %.1e" % (k.replace("rel_error_pointact_", "").replace("_vs_this", ""), v)
            for k, v in r.items() if k.startswith("rel_error") and k.endswith("vs_this"))) for r in peer_rows
            if r["threads"] == peer_rows[0]["threads"]]
        md.append("Chunk agreement (relative Frobenius error of pointact's chunk against the peer's): " + "; ".join(errs) + ".")
        md.append("")
    if pipe:
        md.append("| pipeline | threads | tick p50 / p99 µs | checks | grounding (lift) | head | output | spatial path p50 / p99 µs |")
        md.append("|---|---|---|---|---|---|---|---|")
        for p in pipe["pipeline"]:
            md.append("| H %d %s | %d | %.0f / %.0f | %.1f | %.1f | %.0f | %.1f | %.1f / %.1f |" % (
                p["horizon"], p["precision"], p["threads"], p["tick_us"]["p50"], p["tick_us"]["p99"], p["checks_us"]["p50"],
                p["grounding_us"]["p50"], p["head_us"]["p50"], p["output_us"]["p50"], p["spatial_path_us"]["p50"],
                p["spatial_path_us"]["p99"]))
        md.append("")
    if mem:
        md.append("| memory | threads | plan MB (weights + arena) | resident growth MB | growth / plan | peak RSS MB |")
        md.append("|---|---|---|---|---|---|")
        for p in mem["memory"]:
            md.append("| H %d %s | %d | %.1f (%.1f + %.2f) | %.1f | %.3f | %.0f |" % (
                p["horizon"], p["precision"], p["threads"], p["plan_mb"], p["weights_mb"], p["arena_mb"],
                p["resident_growth_mb"], p["growth_over_plan"], p["peak_rss_mb"]))
        md.append("")
    md.append("| target | met | measured |")
    md.append("|---|---|---|")
    for t in targets:
        md.append("| %s | %s | %s |" % (t["target"], {True: "yes", False: "**no**", None: "–"}[t["met"]], t["detail"]))
    with open(os.path.join(d, "compare.md"), "w") as fh:
        fh.write("\n".join(md) + "\n")
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main())
