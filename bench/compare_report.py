#!/usr/bin/python3
"""Merges pointact-bench's head / pipeline / memory reports and the PyTorch peer's into one JSON and one
markdown summary, side by side per (horizon, threads), and checks the issue's targets (printed, never
asserted: a miss is reported with the ratio reached).

  /usr/bin/python3 bench/compare_report.py RESULTS_DIR   (reads head.json or head-rR.json, pipeline.json,
                                                         memory.json, peer*.json)
"""
import json
import os
import re
import sys


def load(d, name):
    p = os.path.join(d, name)
    return json.load(open(p)) if os.path.exists(p) else None


def median(v):
    v = sorted(v)
    n = len(v)
    return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])


def merge_rounds(reports, key, list_name):
    """One row per key over the rounds: p50 = the median of the rounds' p50s, with their min and max (the
    rounds' other percentiles are not merged and are left out)."""
    groups = {}
    for rep in reports:
        for r in rep[list_name]:
            groups.setdefault(key(r), []).append(r)
    rows = []
    for k, rs in groups.items():
        ok = [r for r in rs if "p50_ms" in r]
        if not ok:
            rows.append(dict(rs[0]))
            continue
        row = {n: v for n, v in ok[0].items() if n not in ("p90_ms", "p99_ms", "min_ms", "max_ms", "mean_ms")}
        # A profile (pointact-bench head --profile) from whichever round took one.
        prof = next((r["profile"] for r in ok if "profile" in r), None)
        if prof is not None:
            row["profile"] = prof
        p50s = [r["p50_ms"] for r in ok]
        row.update(p50_ms=median(p50s), p50_ms_rounds=p50s, p50_ms_min=min(p50s), p50_ms_max=max(p50s),
                   rounds=len(ok))
        rows.append(row)
    return rows


def floor_parts(work, m):
    """(compute, memory) floors in ms of work given in GMAC and GB per chunk, from one thread count's
    figures, as pointact-bench computes them (None: a peak the probe could not measure)."""
    i8, f32, bw = m["int8_peak_gmacs"], m["fp32_peak_gmacs"], m["dram_read_gbs"]
    compute = 0.0
    for gmac, peak in ((work[0], i8), (work[1], f32)):
        if gmac > 0:
            if not peak > 0:
                return None, (work[2] + work[3]) * 1e3 / bw
            compute += gmac * 1e3 / peak
    return compute, (work[2] + work[3]) * 1e3 / bw


def set_floor(row, machine):
    """The floor of a merged pointact row from the merged machine figures, as pointact-bench computes it."""
    m = next(p for p in machine["per_threads"] if p["threads"] == row["threads"])
    # The weights and the K/V the attention reads.
    compute, memory = floor_parts((row["int8_gmac"], row["fp32_gmac"], row["weight_gb_streamed"],
                                   row.get("kv_gb_read", 0.0)), m)
    floor = max(compute, memory) if compute is not None else None
    row.update(floor_compute_ms=compute, floor_memory_ms=memory, floor_ms=floor,
               bound="compute" if floor is not None and compute >= memory else ("memory" if floor else "undefined"),
               ratio_to_floor=row["p50_ms"] / floor if floor else None)


def explain_miss(row, machine):
    """Where a row's distance from its floor goes, part by part, from its profile (every op timed): each
    part against its own floor. The parts' floors add up to at least the chunk's, which lets one part's
    compute overlap another's weight streaming; that difference is listed as its own line, so the lines'
    excess adds up to the profiled chunk's distance from the floor. None without a profile."""
    prof = row.get("profile")
    if not prof or row.get("floor_ms") is None:
        return None
    m = next(p for p in machine["per_threads"] if p["threads"] == row["threads"])
    parts, floors, timed = [], 0.0, 0.0
    for p in prof["parts"]:
        if p["calls_per_chunk"] == 0:
            continue
        compute, memory = floor_parts((p["int8_gmac_per_chunk"], p["fp32_gmac_per_chunk"], p["weight_gb_per_chunk"],
                                       p["kv_gb_per_chunk"]), m)
        if compute is None:
            return None
        floor = max(compute, memory)
        floors += floor
        timed += p["ms_per_chunk"]
        parts.append(dict(work=p["work"], ms=p["ms_per_chunk"], floor_ms=floor,
                          bound=("compute" if compute >= memory else "memory") if floor > 0 else None,
                          above_floor_ms=p["ms_per_chunk"] - floor))
    parts.append(dict(work="between ops (loop, clock reads)", ms=prof["ms_per_chunk"] - timed, floor_ms=0.0, bound=None,
                      above_floor_ms=prof["ms_per_chunk"] - timed))
    parts.append(dict(work="phases that cannot overlap (the parts' floors above the chunk's)", ms=None, floor_ms=None,
                      bound=None, above_floor_ms=floors - row["floor_ms"]))
    distance = prof["ms_per_chunk"] - row["floor_ms"]
    for p in parts:
        p["share_of_distance"] = p["above_floor_ms"] / distance if distance > 0 else None
    parts.sort(key=lambda p: -p["above_floor_ms"])
    return dict(profiled_chunks=prof["chunks"], profiled_ms_per_chunk=prof["ms_per_chunk"], floor_ms=row["floor_ms"],
                distance_ms=distance, parts=parts)


def merge_machines(machines):
    """The best figure of every probe of every round, per thread count, with every DRAM probe listed."""
    m = dict(machines[0])
    per = {}
    for mm in machines:
        for p in mm["per_threads"]:
            q = per.setdefault(p["threads"], dict(p, dram_read_gbs_probes=[], core_to_core_ns_probes=[]))
            for k in ("int8_peak_gmacs", "fp32_peak_gmacs"):
                q[k] = max(q[k], p[k])
            if p["dram_read_gbs"] >= q["dram_read_gbs"]:
                q["dram_read_gbs"], q["dram_read_method"] = p["dram_read_gbs"], p.get("dram_read_method", "")
            q["dram_read_gbs_probes"] += p.get("dram_read_gbs_probes", [p["dram_read_gbs"]])
            q["core_to_core_ns_probes"] += p.get("core_to_core_ns_probes", [])
    for q in per.values():
        if not q["core_to_core_ns_probes"]:
            del q["core_to_core_ns_probes"]
    m["per_threads"] = [per[t] for t in sorted(per)]
    return m


def main():
    d = sys.argv[1]
    # In round order (head-r2 before head-r10), then the rest.
    num = lambda f: int(re.match(r"[a-z]+-r(\d+)", f).group(1)) if re.match(r"[a-z]+-r\d+", f) else 0
    files = sorted(os.listdir(d), key=lambda f: (num(f), f))
    pipe, mem = (load(d, n) for n in ("pipeline.json", "memory.json"))
    # Round R of bench/compare.sh wrote head-rR.json and peer-rR-tT.json (one peer process per thread
    # count); a single pointact-bench run writes head.json.
    heads = [load(d, f) for f in files if f.startswith("head") and f.endswith(".json")]
    peers = [load(d, f) for f in files if f.startswith("peer") and f.endswith(".json")]
    if not heads:
        print("compare_report: no head.json or head-rR.json in %s" % d, file=sys.stderr)
        return 1
    head = dict(heads[0], machine=merge_machines([h["machine"] for h in heads]),
                head=merge_rounds(heads, lambda r: (r["horizon"], r["precision"], r["threads"], r["kv_cache"]), "head"),
                rounds=len(heads))
    # Each round probed the machine: every floor uses the best figures of all of them (the lowest floor).
    for r in head["head"]:
        set_floor(r, head["machine"])
    peer = None
    if peers:
        # The metadata of a run with the environment's BLAS settings (not the -blas-auto rerun), and every
        # BLAS setting the peer ran with.
        main_peer = next((p for f, p in zip([f for f in files if f.startswith("peer") and f.endswith(".json")], peers)
                          if not f.endswith("-blas-auto.json")), peers[0])
        blas = []
        for p in peers:
            if p.get("blas") not in blas:
                blas.append(p.get("blas"))
        peer = dict(main_peer, blas="; ".join(b for b in blas if b), peer=merge_rounds(
            peers, lambda r: (r["horizon"], r["precision"], r.get("threads")), "peer"))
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
            # The peer at its best: the fastest of every engine, setting and thread count up to t it tried
            # for this precision (PyTorch's fp32 can be slower on 2 threads than on 1).
            tried = [r for r in peer_rows if r["horizon"] == h and r["threads"] <= t and r["precision"].startswith(prefix)]
            return min(tried, key=lambda r: r["p50_ms"]) if tried else None

        row = dict(horizon=h, threads=t)
        for prec in ("int8", "fp32"):
            for kv in ("cold", "warm"):
                r = pa(prec, kv)
                if r:
                    row["pointact_%s_%s_p50_ms" % (prec, kv)] = r["p50_ms"]
                    row["floor_%s_%s_ms" % (prec, kv)] = r["floor_ms"]
                    row["ratio_to_floor_%s_%s" % (prec, kv)] = r["ratio_to_floor"]
        for prefix, name in (("fp32", "torch_fp32_best"), ("int8", "torch_int8_best")):
            r = pt(prefix)
            if r:
                row[name + "_p50_ms"] = r["p50_ms"]
                row[name + "_config"] = "%s, %d thread%s" % (r["precision"], r["threads"], "s" if r["threads"] > 1 else "")
                if "pointact_int8_cold_p50_ms" in row:
                    # Same work: the peer computes the cross-attention K/V once per call, as pointact's cold case.
                    row["speedup_pointact_int8_vs_" + name] = r["p50_ms"] / row["pointact_int8_cold_p50_ms"]
                if "pointact_fp32_cold_p50_ms" in row:
                    row["speedup_pointact_fp32_vs_" + name] = r["p50_ms"] / row["pointact_fp32_cold_p50_ms"]
        rows.append(row)

    targets = []
    def target(name, value, ok, detail, row=None):
        t = dict(target=name, value=value, met=bool(ok) if value is not None else None, detail=detail)
        if row is not None and t["met"] is False:
            t["why"] = explain_miss(row, m)  # None: no profile
        targets.append(t)

    # Issue 17's floor targets: H16 int8 at <= 1.5x its floor on 2 threads, <= 1.4x on 1.
    for threads, bound in ((2, 1.5), (1, 1.4)):
        r16 = next((r for r in rows if r["horizon"] == 16 and r["threads"] == threads), None)
        for kv in ("cold", "warm") if r16 else ():
            v = r16.get("ratio_to_floor_int8_%s" % kv)
            hr = next((r for r in head["head"] if (r["horizon"], r["precision"], r["threads"], r["kv_cache"]) ==
                       (16, "int8", threads, kv)), None)
            target("H16 int8 %d thread%s, K/V %s: latency <= %.1fx floor" % (threads, "s" if threads > 1 else "", kv,
                                                                              bound),
                   v, v is not None and v <= bound, "measured / floor = %.2f" % v if v is not None else "not measured",
                   hr)
    t16 = next((r for r in rows if r["horizon"] == 16 and r["threads"] == 2), None)
    if t16:
        v = t16.get("speedup_pointact_int8_vs_torch_fp32_best")
        target("H16 int8 2 threads: >= 5x faster than the fastest PyTorch fp32", v, v is not None and v >= 5.0,
               "%.1fx (vs %s)" % (v, t16["torch_fp32_best_config"]) if v is not None else "peer not run")
        v = t16.get("speedup_pointact_int8_vs_torch_int8_best")
        target("H16 int8 2 threads: >= 5x faster than the fastest PyTorch int8", v, v is not None and v >= 5.0,
               "%.1fx (vs %s)" % (v, t16["torch_int8_best_config"]) if v is not None else "peer int8 not run")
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
        "%d thread(s): int8 peak %.0f GMAC/s, fp32 peak %.0f GMAC/s, DRAM read %.1f GB/s (%s; every probe: %s)%s" % (
            t, p["int8_peak_gmacs"], p["fp32_peak_gmacs"], p["dram_read_gbs"], p.get("dram_read_method") or "?",
            ", ".join("%.1f" % g for g in p.get("dram_read_gbs_probes", [])),
            ", core-to-core handoff %s ns (bench/README: where the threads sit)" % ", ".join(
                "%.0f" % g for g in p["core_to_core_ns_probes"]) if p.get("core_to_core_ns_probes") else "")
        for t, p in sorted(per.items()))), ""]
    if peer:
        md.append("PyTorch %s, BLAS %s, quantised engines tried: %s, K/V %s. The PyTorch columns are its fastest "
                  "configuration for that row (named under the table; every configuration in the next table)." % (
                      peer["torch_version"], peer.get("blas", "?"), ", ".join(peer.get("quantized_engines", [])) or "none",
                      peer["kv_cache"]))
        md.append("")
    f = lambda r, k, fmt="%.0f": (fmt % r[k]) if r.get(k) is not None else "–"
    md.append("| H | threads | pointact int8 cold / warm ms | floor int8 cold / warm ms | measured / floor | pointact fp32 "
              "cold / warm ms | fastest PyTorch fp32 ms | fastest PyTorch int8 ms | int8 speedup vs fastest PyTorch fp32 / int8 |")
    md.append("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        md.append("| %d | %d | %s / %s | %s / %s | %s / %s | %s / %s | %s | %s | %s / %s |" % (
            r["horizon"], r["threads"], f(r, "pointact_int8_cold_p50_ms"), f(r, "pointact_int8_warm_p50_ms"),
            f(r, "floor_int8_cold_ms"), f(r, "floor_int8_warm_ms"), f(r, "ratio_to_floor_int8_cold", "%.2f"),
            f(r, "ratio_to_floor_int8_warm", "%.2f"), f(r, "pointact_fp32_cold_p50_ms"), f(r, "pointact_fp32_warm_p50_ms"),
            f(r, "torch_fp32_best_p50_ms"), f(r, "torch_int8_best_p50_ms"),
            f(r, "speedup_pointact_int8_vs_torch_fp32_best", "%.1fx"),
            f(r, "speedup_pointact_int8_vs_torch_int8_best", "%.1fx")))
    md.append("")
    if head["rounds"] > 1:
        md.append("%s %d rounds; each figure is the median of the rounds' p50s (min / max over the rounds below); "
                  "each floor uses the best probe of all rounds." % (
                      "pointact and the PyTorch peer ran interleaved (A B A B ...)," if peer else "pointact ran",
                      head["rounds"]))
        md.append("")
    md.append("| pointact | H | threads | K/V | p50 ms (median) | min / max over rounds | floor ms | measured / floor |")
    md.append("|---|---|---|---|---|---|---|---|")
    for r in sorted(head["head"], key=lambda r: (r["horizon"], r["precision"], r["threads"], r["kv_cache"])):
        md.append("| %s | %d | %d | %s | %.1f | %.1f / %.1f | %s | %s |" % (
            r["precision"], r["horizon"], r["threads"], r["kv_cache"], r["p50_ms"], r.get("p50_ms_min", r["p50_ms"]),
            r.get("p50_ms_max", r["p50_ms"]), f(r, "floor_ms", "%.1f"), f(r, "ratio_to_floor", "%.2f")))
    md.append("")
    if peer:
        md.append("Fastest PyTorch configuration per row: " + "; ".join(
            "H %d %dt: fp32 %s, int8 %s" % (r["horizon"], r["threads"], r.get("torch_fp32_best_config", "–"),
                                            r.get("torch_int8_best_config", "–")) for r in rows) + ".")
        md.append("")
        md.append("| PyTorch configuration | H | threads | p50 ms (median) | min / max over rounds | chunks per round |")
        md.append("|---|---|---|---|---|---|")
        for r in sorted(peer["peer"], key=lambda r: (r["horizon"], r.get("threads") or 0, r["precision"])):
            if "p50_ms" in r:
                md.append("| %s | %d | %d | %.0f | %.0f / %.0f | %d |" % (
                    r["precision"], r["horizon"], r["threads"], r["p50_ms"], r["p50_ms_min"], r["p50_ms_max"],
                    r["chunks"]))
            else:
                md.append("| %s | %d | – | not run: %s | | |" % (r["precision"], r["horizon"], r["skipped"]))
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
    for t in (t for t in targets if "why" in t):
        why = t["why"]
        md.append("")
        if why is None:
            md.append("**%s**: missed (%s); no profile to explain it (compare.sh profiles round 1)." % (
                t["target"], t["detail"]))
            continue
        md.append("**%s**: missed (%s, from the p50). Where the distance goes: %d profiled chunks (every op timed, "
                  "after the timed ones) took %.1f ms per chunk against the floor's %.1f, %.1f ms above it; each part "
                  "against its own floor, largest first, its share a share of that profiled distance." % (
                      t["target"], t["detail"], why["profiled_chunks"], why["profiled_ms_per_chunk"], why["floor_ms"],
                      why["distance_ms"]))
        md.append("")
        md.append("| work | ms / chunk | its floor ms (bound) | measured / floor | above floor ms | share of the distance |")
        md.append("|---|---|---|---|---|---|")
        for p in why["parts"]:
            md.append("| %s | %s | %s | %s | %.2f | %s |" % (
                p["work"], "%.2f" % p["ms"] if p["ms"] is not None else "",
                "%.2f (%s)" % (p["floor_ms"], p["bound"]) if p["bound"] else ("" if p["floor_ms"] is None else "–"),
                "%.2f" % (p["ms"] / p["floor_ms"]) if p["floor_ms"] else "", p["above_floor_ms"],
                "%.0f %%" % (100 * p["share_of_distance"]) if p["share_of_distance"] is not None else ""))
    with open(os.path.join(d, "compare.md"), "w") as fh:
        fh.write("\n".join(md) + "\n")
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main())
