#!/usr/bin/python3
"""Fig 4 over several seeds: for gamma = 0.01, 1, 100 and seeds 1..N (independent random starts, one
stream per purpose: docs/random.md) runs (a) fig4a.toml (constant growth to 4.6 cycles), then from
its 4.6-cycle checkpoint (b) fig4b.toml (growth arrested 2 cycles) and (c) fig4c.toml
(re-randomised, then arrested), each with run.seed = the seed and one thread per run. Measures from
the runs' own outputs (series.csv, cells_NNNN.csv, adjacency_NNNN.csv): spots at 0, 1, 2, 3, 4 and
4.6 cycles, the mean spot size, the coefficient of variation of rho_A over the cells ("blur"), the
fraction of cells above rho_sw = 0.5, and the same after (b) and (c). Writes figures/fig4/seeds.csv
(one row per gamma and seed), seeds.md (mean and 95 % t-interval over seeds per gamma) and the
claims table (the paper's statements with a verdict by the rules in claims()) into results.md
between its "claims" markers. Resumable: a run whose summary.json says "ok" is not run again.

usage: /usr/bin/python3 figures/fig4/seeds.py [--seeds 5] [--jobs 2] [--bin build/turingvertex]
                                              [--out runs/fig4_seeds]
       /usr/bin/python3 figures/fig4/seeds.py --tables   (rewrite seeds.md and results.md from seeds.csv)
"""
import argparse
import concurrent.futures
import csv
import os
import statistics
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "figures", "tools"))
from spots import spots  # noqa: E402
from stats import fmt  # noqa: E402
from tables import write_between_markers  # noqa: E402
import runs  # noqa: E402

GAMMAS = ["0.01", "1", "100"]
TAU = 50.0          # fig4a.toml: growth.tau_cycle (the default 50)
OUT_EVERY = 10.0    # fig4a.toml: output.every
CYCLES = [0, 1, 2, 3, 4, 4.6]
RHO_SW = 0.5


def run(binary, scene, folder, sets):
    """Runs one scene of this folder unless folder already holds an ok run; returns its summary."""
    return runs.run(binary, os.path.join(HERE, scene), folder, sets)


def conc_stats(folder, index):
    """(coefficient of variation of rho_A over cells, fraction of cells above rho_sw) at an output."""
    with open(os.path.join(folder, f"cells_{index:04d}.csv"), newline="") as f:
        a = [float(r["conc_A"]) for r in csv.DictReader(f)]
    m = statistics.fmean(a)
    return statistics.pstdev(a) / m, sum(x > RHO_SW for x in a) / len(a)


def replicate(binary, out, gamma, seed):
    """Runs (a), (b), (c) for one gamma and seed and measures them."""
    a_dir = os.path.join(out, f"a_g{gamma}_seed{seed}")
    common = [f"turing.gamma={gamma}", f"run.seed={seed}"]
    sa = run(binary, "fig4a.toml", a_dir, common)
    row = {"gamma": gamma, "seed": seed, "status_a": sa["status"], "cpu_s_a": round(sa["cpu_s"], 1)}
    if sa["status"] != "ok":
        return row
    last = round(4.6 * TAU / OUT_EVERY)
    for c in CYCLES:
        k = round(c * TAU / OUT_EVERY)
        s = spots(a_dir, k, RHO_SW)
        row[f"spots_{c}"] = s["spots"]
        if c in (1, 4.6):
            row[f"spot_size_{c}"] = round(s["mean_spot_size"], 2)
    row["cells_4.6"] = spots(a_dir, last, RHO_SW)["cells"]
    cv, above = conc_stats(a_dir, last)
    row["cv_4.6"], row["above_4.6"] = round(cv, 4), round(above, 4)
    start = os.path.join(a_dir, f"checkpoint_{last:04d}.tvc")
    for v in ("b", "c"):
        d = os.path.join(out, f"{v}_g{gamma}_seed{seed}")
        sv = run(binary, f"fig4{v}.toml", d, common + [f"tissue.path={start}"])
        row[f"status_{v}"] = sv["status"]
        row[f"cpu_s_{v}"] = round(sv["cpu_s"], 1)
        if sv["status"] == "ok":
            s = spots(d, None, RHO_SW)
            cv, above = conc_stats(d, s["output"])
            row[f"spots_{v}"], row[f"cv_{v}"], row[f"above_{v}"] = s["spots"], round(cv, 4), round(above, 4)
    print(f"gamma {gamma} seed {seed}: {row['status_a']}, spots {row.get('spots_1')} -> {row.get('spots_4.6')}, "
          f"b {row.get('spots_b')}, c {row.get('spots_c')}", file=sys.stderr)
    return row


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "turingvertex"))
    ap.add_argument("--out", default=os.path.join(ROOT, "runs", "fig4_seeds"))
    ap.add_argument("--tables", action="store_true", help="no runs: tables from the committed seeds.csv")
    a = ap.parse_args()
    if a.tables:
        with open(os.path.join(HERE, "seeds.csv"), newline="") as f:
            write_tables(list(csv.DictReader(f)))
        return
    os.makedirs(a.out, exist_ok=True)
    jobs = [(g, s) for s in range(1, a.seeds + 1) for g in GAMMAS]
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        rows = list(pool.map(lambda j: replicate(a.bin, a.out, *j), jobs))
    rows.sort(key=lambda r: (GAMMAS.index(r["gamma"]), r["seed"]))
    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with open(os.path.join(HERE, "seeds.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    write_tables(rows)


def of(rows, gamma, key):
    return [float(x[key]) for x in rows if x["gamma"] == gamma and x.get(key) not in (None, "")]


def write_tables(rows):
    n_seeds = len({int(x["seed"]) for x in rows})
    lines = [f"Fig 4 over {n_seeds} seeds (written by `figures/fig4/seeds.py` from `seeds.csv`): mean ± 95 % "
             "t-interval half-width over seeds, the seeds' values in brackets. Spots: connected groups of "
             "cells with ρ_A > ρ_sw = 0.5; c.v.: s.d./mean of ρ_A over the cells.", "",
             "| γ | runs ok (a/b/c) | cells at 4.6 | spots at 0 / 1 / 2 / 3 / 4 / 4.6 cycles (a) | mean spot size "
             "1 → 4.6 (cells) | c.v. at 4.6 | above ρ_sw at 4.6 | (b) spots | (b) above ρ_sw | (c) spots | "
             "CPU s (a) |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for g in GAMMAS:
        r = [x for x in rows if x["gamma"] == g]
        ok = "/".join(str(sum(x.get(f"status_{v}") == "ok" for x in r)) for v in "abc")
        counts = " / ".join(f"{statistics.fmean(of(rows, g, f'spots_{c}')):.3g}" if of(rows, g, f"spots_{c}")
                            else "–" for c in CYCLES)
        each = ", ".join(str(int(v)) for v in of(rows, g, "spots_4.6"))
        lines.append(f"| {g} | {ok}/{len(r)} | {fmt(of(rows, g, 'cells_4.6'))} | {counts} (4.6: {fmt(of(rows, g, 'spots_4.6'))}; "
                     f"{each}) | {fmt(of(rows, g, 'spot_size_1'))} → {fmt(of(rows, g, 'spot_size_4.6'))} | "
                     f"{fmt(of(rows, g, 'cv_4.6'))} | {fmt(of(rows, g, 'above_4.6'))} | "
                     f"{fmt(of(rows, g, 'spots_b'))} ({', '.join(str(int(v)) for v in of(rows, g, 'spots_b'))}) | "
                     f"{fmt(of(rows, g, 'above_b'))} | "
                     f"{fmt(of(rows, g, 'spots_c'))} ({', '.join(str(int(v)) for v in of(rows, g, 'spots_c'))}) | "
                     f"{fmt(of(rows, g, 'cpu_s_a'))} |")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(HERE, "seeds.md"), "w") as f:
        f.write(text)
    print(text)
    table = claims(rows)
    write_between_markers(os.path.join(HERE, "results.md"), "<!-- claims: written by figures/fig4/seeds.py -->",
                          "<!-- end of claims -->", table)
    print(table)
    import verdicts  # figures/tools (on sys.path): the per-figure verdict table follows the claims
    verdicts.write(os.path.dirname(HERE))


def verdict(flags):
    """'reproduced' when every seed shows it, 'partly' when at least one does, else 'not'."""
    if flags and all(flags):
        return "reproduced"
    return "partly" if any(flags) else "not"


def claims(rows):
    """The paper's Fig 4 statements (docs/model.md §8, the paper's text on Fig 4) against the runs.
    Rules, fixed before looking at the numbers: a per-seed criterion is stated for each claim, and
    the verdict is verdict() over the seeds."""
    out = ["| claim (paper) | measured (mean ± 95 % interval over seeds) | rule per seed | verdict |",
           "|---|---|---|---|"]

    def pair(g, k1, k2):
        return list(zip(of(rows, g, k1), of(rows, g, k2)))

    p1 = pair("1", "spots_1", "spots_4.6")
    out.append(f"| (a) γ = 1 keeps its spot count during growth | {fmt(of(rows, '1', 'spots_1'))} spots at 1 cycle → "
               f"{fmt(of(rows, '1', 'spots_4.6'))} at 4.6 | count at 4.6 cycles ≤ count at 1 cycle + 1 | "
               f"{verdict([b <= a + 1 for a, b in p1])} ({sum(b <= a + 1 for a, b in p1)}/{len(p1)}) |")
    p100 = pair("100", "spots_1", "spots_4.6")
    out.append(f"| (a) γ = 100 gains spots during growth | {fmt(of(rows, '100', 'spots_1'))} → "
               f"{fmt(of(rows, '100', 'spots_4.6'))} | count at 4.6 cycles ≥ count at 1 cycle + 2 | "
               f"{verdict([b >= a + 2 for a, b in p100])} ({sum(b >= a + 2 for a, b in p100)}/{len(p100)}) |")
    gain = {g: [b - a for a, b in pair(g, "spots_1", "spots_4.6")] for g in ("1", "100")}
    flags = [g100 > g1 for g1, g100 in zip(gain["1"], gain["100"])]
    out.append(f"| (a) γ = 100 gains more than γ = 1 | gain 1 → 4.6 cycles: γ = 1 {fmt(gain['1'])}, γ = 100 "
               f"{fmt(gain['100'])} | gain at γ = 100 > gain at γ = 1 (same seed) | {verdict(flags)} "
               f"({sum(flags)}/{len(flags)}) |")
    cv = {g: of(rows, g, "cv_4.6") for g in GAMMAS}
    flags = [a < min(b, c) for a, b, c in zip(cv["0.01"], cv["1"], cv["100"])]
    out.append(f"| (a) γ = 0.01 blurs: no steady spots, the activator spread out | c.v. of ρ_A at 4.6 cycles: "
               f"γ = 0.01 {fmt(cv['0.01'])}, γ = 1 {fmt(cv['1'])}, γ = 100 {fmt(cv['100'])} | c.v. at γ = 0.01 "
               f"below both others (same seed) | {verdict(flags)} ({sum(flags)}/{len(flags)}) |")
    ab = of(rows, "0.01", "above_b")
    flags = [x >= 0.5 for x in ab]
    out.append(f"| (b) γ = 0.01: the activator rises in the whole tissue | {fmt(ab)} of the cells above ρ_sw after "
               f"(b) | at least half of the cells above ρ_sw | {verdict(flags)} ({sum(flags)}/{len(flags)}) |")
    for g in ("1", "100"):
        pb = pair(g, "spots_4.6", "spots_b")
        flags = [abs(b - a) <= max(1.0, 0.25 * a) for a, b in pb]
        out.append(f"| (b) γ = {g}: spot count after 2 arrested cycles similar to 4.6 cycles | "
                   f"{fmt(of(rows, g, 'spots_4.6'))} → {fmt(of(rows, g, 'spots_b'))} | change ≤ max(1, 25 %) of the count | "
                   f"{verdict(flags)} ({sum(flags)}/{len(flags)}) |")
    for g in GAMMAS:
        pc = pair(g, "spots_b", "spots_c")
        flags = [c > b for b, c in pc]
        out.append(f"| (c) γ = {g}: re-randomised at 4.6 cycles gives more spots than (b) | (b) "
                   f"{fmt(of(rows, g, 'spots_b'))}, (c) {fmt(of(rows, g, 'spots_c'))} | (c) > (b) | "
                   f"{verdict(flags)} ({sum(flags)}/{len(flags)}) |")
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    main()
