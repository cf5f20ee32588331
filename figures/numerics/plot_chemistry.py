#!/usr/bin/python3
"""Chemistry work-precision study: plots and README tables from the study's CSVs.

Made by:  ./build/turingvertex study-chemistry --out figures/numerics 2> figures/numerics/chemistry_study.log
          /usr/bin/python3 figures/numerics/plot_chemistry.py figures/numerics            # PNGs
          /usr/bin/python3 figures/numerics/plot_chemistry.py figures/numerics --tables   # + README tables

Reads chemistry_error.csv (the sweep), chemistry_reference.csv (references, their checks and the
gamma-scaling checks) and chemistry_horizon.csv (where the pattern forms). Writes
chemistry_error.png (error vs CPU time), chemistry_error_steps.png (error vs steps),
chemistry_horizon.png, and with --tables the tables of README_chemistry.md between its
<!-- BEGIN x --> / <!-- END x --> markers. Stdlib + matplotlib.
"""
import csv
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools"))
from tables import write_between_markers  # noqa: E402

INTEGRATORS = ["euler", "imex", "imex2", "split", "ros2"]
THEORY = {"euler": 1, "imex": 1, "imex2": 2, "split": 1, "ros2": 2}
STYLES = {"euler": ("C0", "o"), "imex": ("C1", "s"), "imex2": ("C2", "^"), "split": ("C4", "v"), "ros2": ("C3", "D")}
# a point is in the asymptotic range when its error is below this and it found the reference's
# pattern (same spot count); above NOISE x the reference's own agreement it is resolved
ASYMPTOTIC_MAX = 0.05
NOISE = 10


def read(folder, name):
    with open(os.path.join(folder, name)) as f:
        return list(csv.DictReader(f))


def num(x):
    return float(x) if x not in ("", "nan") else math.nan


def sci(x, digits=2):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    if x == 0:
        return "0"
    e = math.floor(math.log10(abs(x)))
    m = x / 10 ** e
    if round(m, digits - 1) >= 10:
        m, e = m / 10, e + 1
    s = f"{m:.{digits - 1}f}"
    return s if e == 0 else f"{s}e{e}"


class Study:
    def __init__(self, folder):
        self.rows = read(folder, "chemistry_error.csv")
        for r in self.rows:
            for k in ("gamma", "chi", "tau_end", "dt", "gamma_dt", "step_tolerance", "error", "cpu_s"):
                r[k] = num(r[k])
            for k in ("steps", "rejected", "repeats", "spots"):
                r[k] = int(r[k])
        self.refs = read(folder, "chemistry_reference.csv")
        for r in self.refs:
            for k in ("gamma", "chi", "tau_end", "tol", "check_tol", "difference", "max_rho_A", "cpu_s", "check_cpu_s"):
                r[k] = num(r[k])
            for k in ("steps", "check_steps", "spots"):
                r[k] = int(r[k])
        self.horizon = [r for r in read(folder, "chemistry_horizon.csv") if float(r["gamma"]) == 1]
        self.gammas = sorted({r["gamma"] for r in self.rows})
        self.chis = sorted({r["chi"] for r in self.rows})

    def reference(self, chi):
        return next(r for r in self.refs if r["kind"] == "reference" and r["chi"] == chi)

    def points(self, gamma, chi, integ):
        pts = [r for r in self.rows if r["gamma"] == gamma and r["chi"] == chi and r["integrator"] == integ]
        return sorted(pts, key=lambda r: r["steps"])

    def valid(self, gamma, chi, integ):
        """Points in the asymptotic, resolved range, fewest steps first (ros2: only where the tolerance,
        not the largest step dt, sets the steps: more than 1.5x the steps at dt)."""
        ref = self.reference(chi)
        floor = NOISE * ref["difference"]
        return [r for r in self.points(gamma, chi, integ)
                if r["status"] == "ok" and floor < r["error"] < ASYMPTOTIC_MAX and r["spots"] == ref["spots"]
                and (integ != "ros2" or r["steps"] > 1.5 * r["tau_end"] / (r["gamma"] * r["dt"]))]

    def orders(self, gamma, chi, integ):
        """Pairwise observed orders -d log(error) / d log(steps) over the valid points."""
        v = self.valid(gamma, chi, integ)
        return [-math.log(b["error"] / a["error"]) / math.log(b["steps"] / a["steps"])
                for a, b in zip(v, v[1:]) if b["steps"] != a["steps"]]


def plot(study, folder):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for xkey, xlabel, name in (("cpu_s", "CPU time per run [s]", "chemistry_error.png"),
                               ("steps", "accepted steps", "chemistry_error_steps.png")):
        fig, axes = plt.subplots(len(study.chis), len(study.gammas), figsize=(4.2 * len(study.gammas),
                                 3.5 * len(study.chis)), squeeze=False)
        for i, chi in enumerate(study.chis):
            floor = NOISE * study.reference(chi)["difference"]
            for j, gamma in enumerate(study.gammas):
                ax = axes[i][j]
                for integ in INTEGRATORS:
                    colour, marker = STYLES[integ]
                    pts = study.points(gamma, chi, integ)
                    ok = [r for r in pts if r["status"] == "ok"]
                    if ok:
                        ax.plot([r[xkey] for r in ok], [max(r["error"], 1e-16) for r in ok], marker=marker,
                                color=colour, label=integ, markersize=4)
                    for r in ok:
                        if r["setting"]:
                            ax.plot(r[xkey], max(r["error"], 1e-16), marker="*", color="k", markersize=11,
                                    markerfacecolor="none")
                    bad = [r for r in pts if r["status"] != "ok"]
                    if bad and xkey == "cpu_s":
                        ax.plot([max(r[xkey], 1e-4) for r in bad], [1.0] * len(bad), "x", color=colour,
                                markersize=8)
                ax.axhline(floor, color="grey", ls=":", lw=1)
                ax.set_xscale("log")
                ax.set_yscale("log")
                ax.set_title(f"gamma = {gamma:g}, chi = {chi:g}, gamma T = {study.rows[0]['tau_end']:g}", fontsize=9)
                ax.set_xlabel(xlabel)
                ax.set_ylabel("max rel. error vs reference")
                ax.grid(True, which="both", alpha=0.3)
                if i == 0 and j == 0:
                    ax.legend(title="x = blow-up, * = paper/figures", fontsize=7, title_fontsize=7)
        fig.tight_layout()
        fig.savefig(os.path.join(folder, name), dpi=80)
        plt.close(fig)
        print("wrote", os.path.join(folder, name))

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.5))
    for chi in study.chis:
        h = [r for r in study.horizon if float(r["chi"]) == chi]
        tau = [float(r["tau"]) for r in h]
        axes[0].plot(tau, [float(r["diff_tol_vs_tol_over_10"]) for r in h], "o-", label=f"chi = {chi:g}")
        axes[1].plot(tau[1:], [float(r["change_since_previous"]) for r in h][1:], "o-", label=f"chi = {chi:g}")
        axes[2].plot(tau, [int(r["spots"]) for r in h], "o-", label=f"chi = {chi:g}")
    tol = float(study.horizon[0]["ref_tol"])
    axes[0].set_ylabel(f"ros2 tol {10 * tol:g} vs {tol:g}")
    axes[1].set_ylabel("rel. change since previous checkpoint")
    axes[2].set_ylabel("spots (rho_A > 0.5)")
    for ax in axes:
        ax.set_xscale("log")
        ax.set_xlabel("gamma t")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_yscale("log")
    axes[1].set_yscale("log")
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "chemistry_horizon.png"), dpi=80)
    plt.close(fig)
    print("wrote", os.path.join(folder, "chemistry_horizon.png"))


def reference_table(study):
    out = ["| kind | γ | χ | γT | tolerance | steps | CPU s | compared with | its steps | difference | max ρ_A | spots |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in study.refs:
        other = f"tol {sci(r['check_tol'], 1)}" if r["kind"] == "reference" else f"γ = 1, tol {sci(r['check_tol'], 1)}"
        out.append(f"| {r['kind']} | {r['gamma']:g} | {r['chi']:g} | {r['tau_end']:g} | {sci(r['tol'], 1)} | "
                   f"{r['steps']} | {r['cpu_s']:.1f} | {other} | {r['check_steps']} | {sci(r['difference'])} | "
                   f"{r['max_rho_A']:.4g} | {r['spots']} |")
    return "\n".join(out) + "\n"


def horizon_table(study):
    out = ["| γt | " + " | ".join(f"χ = {c:g}: ros2 10⁻⁵ vs 10⁻⁶ | change since previous | spots" for c in study.chis)
           + " |", "|---|" + "---|---|---|" * len(study.chis)]
    taus = sorted({float(r["tau"]) for r in study.horizon})
    for tau in taus:
        cells = []
        for chi in study.chis:
            r = next(x for x in study.horizon if float(x["tau"]) == tau and float(x["chi"]) == chi)
            cells += [sci(num(r["diff_tol_vs_tol_over_10"])), sci(num(r["change_since_previous"])), r["spots"]]
        out.append(f"| {tau:g} | " + " | ".join(str(c) for c in cells) + " |")
    return "\n".join(out) + "\n"


def summary_table(study):
    """Per integrator, gamma, chi: the error at the paper's settings, its CPU time, the observed order."""
    out = ["| integrator | γ | χ | setting | error | CPU s | observed order (finest valid pair; range) | theory |",
           "|---|---|---|---|---|---|---|---|"]
    for integ in INTEGRATORS:
        for gamma in study.gammas:
            for chi in study.chis:
                pts = study.points(gamma, chi, integ)
                if integ == "ros2":
                    pick = [r for r in pts if r["setting"] == "figures"]
                    label = "tol 1e-4, dt ≤ 1 (figures)"
                else:
                    pick = [r for r in pts if abs(r["dt"] - 5e-4) < 1e-12]
                    label = "dt = 5e-4 (paper)"
                if pick:
                    r = pick[0]
                    err = sci(r["error"]) if r["status"] == "ok" else "blows up"
                    if r["status"] == "ok" and r["spots"] != study.reference(chi)["spots"]:
                        err += f" ({r['spots']} spot{'' if r['spots'] == 1 else 's'})"
                    cpu = f"{r['cpu_s']:.3g}"
                else:
                    err, cpu = "not run", "—"
                o = study.orders(gamma, chi, integ)
                order = f"{o[-1]:.2f} ({min(o):.2f}–{max(o):.2f})" if o else "—"
                out.append(f"| {integ} | {gamma:g} | {chi:g} | {label} | {err} | {cpu} | {order} | {THEORY[integ]} |")
    return "\n".join(out) + "\n"


def cheapest_table(study, targets=(1e-2, 1e-3, 1e-4)):
    """CPU seconds of the cheapest run per integrator reaching each error level (gamma = 1)."""
    out = ["| χ | integrator | " + " | ".join(f"error ≤ {sci(t, 1)}: CPU s (setting)" for t in targets) + " |",
           "|---|---|" + "---|" * len(targets)]
    for chi in study.chis:
        for integ in INTEGRATORS:
            cells = []
            for target in targets:
                ok = [r for r in study.points(1.0, chi, integ) if r["status"] == "ok" and r["error"] <= target]
                if ok:
                    r = min(ok, key=lambda x: x["cpu_s"])
                    knob = f"tol {sci(r['step_tolerance'], 1)}" if integ == "ros2" else f"γdt {sci(r['gamma_dt'], 2)}"
                    cells.append(f"{r['cpu_s']:.3g} ({knob})")
                else:
                    cells.append("—")
            out.append(f"| {chi:g} | {integ} | " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


def scaling_spread(study):
    """Largest difference in error between gammas at the same gamma dt (fixed-step methods)."""
    worst = 0.0
    for chi in study.chis:
        for integ in INTEGRATORS[:4]:
            by = {}
            for r in study.rows:
                if r["chi"] == chi and r["integrator"] == integ and r["status"] == "ok":
                    by.setdefault(r["gamma_dt"], []).append(r["error"])
            for errs in by.values():
                if len(errs) > 1:
                    worst = max(worst, (max(errs) - min(errs)) / max(errs))
    return worst


def euler_limit_table(folder):
    rows = read(folder, "chemistry_euler_limit.csv")
    out = ["| γ | χ | start | estimate (power iteration) | Gershgorin | measured | measured / estimate |",
           "|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {num(r['gamma']):g} | {num(r['chi']):g} | {r['start']} | {sci(num(r['estimate_power']), 4)} | "
                   f"{sci(num(r['estimate_gershgorin']), 4)} | {sci(num(r['measured_max_dt']), 4)} | "
                   f"{num(r['measured_over_estimate']):.4f} |")
    return "\n".join(out) + "\n"


def extremes_table(folder):
    rows = read(folder, "chemistry_extremes.csv")
    out = ["| case | integrator | dt | duration | status | min m | max ρ_A | CPU s | message |",
           "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        msg = r["message"].replace("|", "/")
        if len(msg) > 160:
            msg = msg[:157] + "…"
        cells = [r["case"], r["integrator"], r["dt"], r["duration"], r["status"],
                 sci(num(r["min_m"]), 3) if r["min_m"] else "", sci(num(r["max_rho_A"]), 3) if r["max_rho_A"] else "",
                 sci(num(r["cpu_s"]), 2) if r["cpu_s"] else "", msg]
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    folder = args[0] if args else os.path.dirname(os.path.abspath(__file__))
    study = Study(folder)
    plot(study, folder)
    if "--tables" in sys.argv:
        readme = os.path.join(folder, "README_chemistry.md")
        for key, text in (("reference", reference_table(study)), ("horizon", horizon_table(study)),
                          ("summary", summary_table(study)), ("cheapest", cheapest_table(study)),
                          ("euler_limit", euler_limit_table(folder)), ("extremes", extremes_table(folder))):
            write_between_markers(readme, f"<!-- BEGIN {key} -->", f"<!-- END {key} -->", text)
        spread = scaling_spread(study)
        write_between_markers(readme, "<!-- BEGIN scaling -->", "<!-- END scaling -->",
                              (f"{sci(spread)}" if spread > 0 else "0 (identical to the 6 digits written)") + "\n")
        print("wrote tables into", readme)


if __name__ == "__main__":
    main()
