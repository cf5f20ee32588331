"""The paper's claims on Figs 5-8 judged seed by seed from the Fig 8 grid's rows (replicates.csv).

Each claim has a rule applied to every seed (or pair of runs from the same seed) that reached the stop
size, and a verdict over the seeds:
  reproduced  the rule holds in every seed (at least 2 seeds);
  partly      it holds in some seeds, not all;
  not         it holds in none;
  contradicts it holds in none and the opposite (the claim's reverse ordering) holds in every seed;
  not yet judged  fewer than 2 seeds.
Used by grid.py (tables between the "claims" markers of figures/fig5..8/results.md). Stdlib only.
"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools"))
from stats import fmt, interval  # noqa: E402

NAMES = {"protrusion": "spherical protrusions / branching", "thin_tube": "thin tubes", "thick_tube": "thick tubes",
         "undulation": "undulation", "none": "no structure"}
HEADER = ["| claim (paper) | measured (mean ± 95 % interval over seeds; per seed) | seeds | rule per seed | verdict |",
          "|---|---|---|---|---|"]


def judge(flags, reverse=None):
    """The verdict over per-seed booleans (reverse: per seed, whether the opposite holds)."""
    n, k = len(flags), sum(flags)
    if n < 2:
        return f"not yet judged ({k}/{n})"
    if k == n:
        return f"reproduced ({k}/{n})"
    if k == 0:
        return f"contradicts (0/{n})" if reverse and all(reverse) else f"not (0/{n})"
    return f"partly ({k}/{n})"


def _done(rows, chi, gamma, reached=True):
    """Per seed: the runs that ended ok at the stop size (reached=False: at --t-max short of it, their class
    then of a smaller tissue)."""
    return {int(r["seed"]): r for r in rows if r["chi"] == chi and r["gamma"] == gamma and r.get("status") == "ok"
            and bool(int(r.get("reached") or 0)) == reached and r.get("class")}


def _each(v, n=3):
    return ", ".join(f"{x:.{n}g}" for x in v)


def class_claim(rows, chi, gamma, paper, later=()):
    """later: rows of the same runs grown past the stop size (figures/fig8/beyond/), shown beside the verdict,
    which stays the one at the stop size (the paper's stage)."""
    d = _done(rows, chi, gamma)
    cls = [d[s]["class"] for s in sorted(d)]
    measured = ", ".join(cls) or "not run"
    dl = _done(list(later), chi, gamma)
    if dl:
        stops = "/".join(sorted({dl[s]["stop_cells"] for s in dl}))
        measured += (f"; grown on to {stops} cells (figures/fig8/beyond/): {', '.join(dl[s]['class'] for s in sorted(dl))}"
                     f", {sum(dl[s]['class'] == paper for s in dl)}/{len(dl)} {paper}")
    return (f"χ = {chi}, γ = {gamma}: {NAMES[paper]}", measured, len(cls), f"class = {paper}",
            judge([c == paper for c in cls]))


def _short(rows, chi, gamma):
    return _done(rows, chi, gamma, reached=False)


def paired(rows, a, b, key, rows_b=None, done_b=None):
    """[(value of run a, value of run b)] per seed where both reached the stop size; a, b = (chi, gamma).
    rows_b / done_b: where run b comes from and which of its runs count (default: rows, _done)."""
    da, db = _done(rows, *a), (done_b or _done)(rows if rows_b is None else rows_b, *b)
    return [(float(da[s][key]), float(db[s][key])) for s in sorted(set(da) & set(db))
            if da[s].get(key) not in (None, "") and db[s].get(key) not in (None, "")]


def more_claim(rows, claim, a, b, key, what, fewer=False, rows_a=None, done_b=None):
    """Claim: key is larger in run a than in run b of the same seed (smaller with fewer=True). rows_a: where
    run a comes from (default rows); done_b: which runs of b count (see paired)."""
    return pairs_claim(claim, paired(rows if rows_a is None else rows_a, a, b, key, rows, done_b), a, b, what, fewer)


def pairs_claim(claim, p, a, b, what, fewer=False):
    """more_claim on given (value of run a, value of run b) pairs, one per seed."""
    la, lb = f"χ = {a[0]}, γ = {a[1]}", f"χ = {b[0]}, γ = {b[1]}"
    if a[0] == b[0]:
        la, lb = f"γ = {a[1]}", f"γ = {b[1]}"
    elif a[1] == b[1]:
        la, lb = f"χ = {a[0]}", f"χ = {b[0]}"
    measured = (f"{what}: {la} {fmt([x for x, _ in p])} ({_each([x for x, _ in p])}), "
                f"{lb} {fmt([y for _, y in p])} ({_each([y for _, y in p])})") if p else "not run"
    holds = [(x < y) if fewer else (x > y) for x, y in p]
    rev = [(x > y) if fewer else (x < y) for x, y in p]
    return (claim, measured, len(p), f"{what} at {la} {'<' if fewer else '>'} at {lb} (same seed)", judge(holds, rev))


RATIO, RATIO_TOL = 1.8, 0.2  # the paper's "about 1.8" (its chi^(1/4) estimate 1.78), read as 1.8 +- 20 %


def ratio_verdict(r):
    """Fig 5's ratio over seeds: reproduced when its 95 % interval lies inside 1.8 +- 20 %, partly when the
    two overlap, not when they do not (contradicts when the interval lies below 1: the thick ones thinner)."""
    lo, hi = RATIO * (1 - RATIO_TOL), RATIO * (1 + RATIO_TOL)
    if len(r) < 2:
        return f"not yet judged ({len(r)} seed{'s' if len(r) != 1 else ''})"
    m, h = interval(r)
    where = f"interval {m - h:.2f} … {m + h:.2f}, 1.8 {'inside' if m - h <= RATIO <= m + h else 'outside'} it"
    if lo <= m - h and m + h <= hi:
        return f"reproduced within 20 % ({where})"
    if m - h <= hi and m + h >= lo:
        return f"partly: overlaps 1.8 ± 20 % ({where})"
    return f"contradicts ({where})" if m + h < 1 else f"not ({where})"


def ratio_claim(rows):
    """Fig 5: the thick (chi 0.1, gamma 1) over thin (chi 0.01, gamma 100) median protrusion diameter ~ 1.8."""
    p = [(x, y) for x, y in paired(rows, ("0.01", "100"), ("0.1", "1"), "median_diameter") if x > 0]
    r = [y / x for x, y in p]
    measured = f"ratio {fmt(r)} ({_each(r)})" if r else "not run"
    return ("thick tubes ≈ 1.8 × as wide as thin ones (median protrusion diameter, χ = 0.1, γ = 1 over "
            "χ = 0.01, γ = 100, same seed)", measured, len(r),
            f"the ratio's 95 % interval over seeds inside {RATIO * (1 - RATIO_TOL):.2f} … {RATIO * (1 + RATIO_TOL):.2f} "
            "(1.8 ± 20 %)", ratio_verdict(r))


def table(claims):
    lines = list(HEADER)
    for c in claims:
        lines.append("| " + " | ".join(str(x) for x in c) + " |")
    return "\n".join(lines) + "\n"


def fig5(rows, later=()):
    return table([class_claim(rows, "0.01", "100", "thin_tube", later), class_claim(rows, "0.1", "1", "thick_tube", later),
                  ratio_claim(rows)])


def fig6(rows):
    a, b = ("0.01", "0.01"), ("0.01", "1")
    return table([
        class_claim(rows, "0.01", "0.01", "protrusion"),
        more_claim(rows, "slow reactions (γ = 0.01) split the protrusions' heads more than γ = 1 (χ = 0.01)",
                   a, b, "head_splits", "heads that split"),
        more_claim(rows, "slow reactions (γ = 0.01) give more branched protrusions than γ = 1 (χ = 0.01, at the stop)",
                   a, b, "branched", "branched protrusions"),
    ])


def fig7(rows):
    a, b = ("0.1", "100"), ("0.1", "1")
    return table([
        class_claim(rows, "0.1", "100", "undulation"),
        more_claim(rows, "at γ = 100 the activator domains move over the tissue faster than at γ = 1 (χ = 0.1)",
                   a, b, "spot_speed_tissue", "domain speed over the tissue (L/T)"),
        more_claim(rows, "fast reactions (γ = 100) give low bulges instead of the tall protrusions of γ = 1 (χ = 0.1)",
                   a, b, "max_length", "longest protrusion", fewer=True),
    ])


def matched_stop(rows, matched, chi, gamma):
    """The stop size of the matched runs (figures/fig8/matched/replicates.csv: the χ = 0.01 runs stopped at
    about the size where the χ = 0.001 runs of this γ ended at --t-max), when every such χ = 0.001 run is
    short of the stop size and the matched runs exist; else None."""
    if not matched or _done(rows, "0.001", gamma) or not _short(rows, "0.001", gamma):
        return None
    stops = sorted({r["stop_cells"] for r in matched if r["chi"] == chi and r["gamma"] == gamma})
    return stops[0] if len(stops) == 1 else None


def mixed_sizes(rows, matched, hi, lo, g, key="median_diameter", what="median protrusion diameter"):
    """When some χ = lo runs of this γ reached the stop size and others ended at --t-max short of it: per
    seed, the comparison at the stop size where the χ = lo run reached it, else with the matched χ = hi run
    of that seed (stopped at about the short run's size). None unless both kinds are paired."""
    reached, short = _done(rows, lo, g), _short(rows, lo, g)
    full, early = _done(rows, hi, g), _done(list(matched), hi, g)
    at_stop = [s for s in sorted(reached) if s in full]
    at_match = [s for s in sorted(short) if s in early and s not in reached]
    if not at_stop or not at_match:
        return None

    def value(r):
        return float(r[key]) if r.get(key) not in (None, "") else None
    p = [(value(full[s]), value(reached[s])) for s in at_stop] + [(value(early[s]), value(short[s])) for s in at_match]
    if any(x is None or y is None for x, y in p):
        return None
    stops = sorted({early[s]["stop_cells"] for s in at_match})
    cells = [int(short[s]["cells"]) for s in at_match]

    def claim(name):
        text = (f"{name}: per seed at the stop size where the χ = {lo} run reached it (seed "
                f"{', '.join(map(str, at_stop))}), else at ~{'/'.join(stops)} cells (seed {', '.join(map(str, at_match))}: "
                f"the χ = {lo} run ended at t = {'/'.join(sorted({short[s]['t_stop'] for s in at_match}))} with "
                f"{min(cells)}–{max(cells)} cells; χ = {hi} stopped at {'/'.join(stops)}, figures/fig8/matched/)")
        return pairs_claim(text, p, (hi, g), (lo, g), what)
    return claim


def fig8(rows, paper, matched=(), later=()):
    """matched: rows of the χ = 0.01 runs stopped early, to compare with χ = 0.001 runs that ended short of
    the stop size at about equal cell count (the paper's comparison is at equal size, not at equal time)."""
    claims = [class_claim(rows, chi, g, cls, later) for (chi, g), cls in
              sorted(paper.items(), key=lambda x: (-float(x[0][0]), float(x[0][1])))]
    for lo, hi in (("0.001", "0.01"), ("0.01", "0.1")):
        for g in ("0.01", "1", "100"):
            name = f"the structures grow with χ ({lo} → {hi}, γ = {g})"
            if lo == "0.001" and (mixed := mixed_sizes(rows, matched, hi, lo, g)):
                claims.append(mixed(name))
                continue
            stop = matched_stop(rows, matched, hi, g) if lo == "0.001" else None
            if stop is None:
                claims.append(more_claim(rows, name, (hi, g), (lo, g), "median_diameter", "median protrusion diameter"))
                continue
            short = _short(rows, lo, g)
            cells = [int(r["cells"]) for r in short.values()]
            claims.append(more_claim(
                rows, f"{name}: at ~{stop} cells (the χ = {lo} runs end at t = "
                      f"{'/'.join(sorted({r['t_stop'] for r in short.values()}))} with {min(cells)}–{max(cells)} cells; "
                      f"χ = {hi} stopped at {stop}, figures/fig8/matched/)",
                (hi, g), (lo, g), "median_diameter", "median protrusion diameter", rows_a=list(matched), done_b=_short))
    return table(claims)
