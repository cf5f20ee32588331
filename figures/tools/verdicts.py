"""The per-figure verdict table: every "claims" table of the figures' results.md collected into
figures/verdicts.md (its claims, and per figure how many are reproduced / partly / not / contradicts /
not yet judged). Usage: /usr/bin/python3 figures/tools/verdicts.py [FIGURES_DIR]. Stdlib only.

A claims table is a markdown table between a "<!-- claims: written by ... -->" line and
"<!-- end of claims -->" whose header has a column starting with "claim" and one named "verdict";
its verdict cells start with one of the words of KINDS.
"""
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
KINDS = ["reproduced", "partly", "not yet judged", "not", "contradicts"]
# Where each figure's claims tables are, in the order of the paper.
SOURCES = [("Fig 3", ["fig3/results.md"]), ("Fig 4", ["fig4/results.md"]), ("Fig 5", ["fig5/results.md"]),
           ("Fig 6", ["fig6/results.md"]), ("Fig 7", ["fig7/results.md"]),
           ("Fig 8", ["fig8/fig8a.md", "fig8/results.md"]), ("Fig 9", ["fig9/results.md"])]
BEGIN, END = "<!-- verdicts: written by figures/tools/verdicts.py -->", "<!-- end of verdicts -->"


def cells(line):
    return [c.strip() for c in line.strip().strip("|").split("|")]


def kind(verdict):
    v = verdict.strip().strip("*").lower()
    for k in KINDS:  # "not yet judged" before "not"
        if v.startswith(k):
            return k
    raise ValueError(f"verdict {verdict!r}: not one of {', '.join(KINDS)}")


def claims_of(path):
    """[(claim, verdict cell)] of every claims table in the file (tables with claim and verdict columns,
    in claims markers; fig8a.md's tables have no markers: every table there with both columns)."""
    with open(path) as f:
        text = f.read()
    blocks = re.findall(r"<!-- claims:[^\n]*-->\n(.*?)<!-- end of claims -->", text, re.S)
    if not blocks:
        blocks = [text]
    out = []
    for block in blocks:
        lines = block.splitlines()
        for i, line in enumerate(lines):
            if not line.startswith("|") or i + 1 >= len(lines) or not lines[i + 1].startswith("|---"):
                continue
            head = [h.lower() for h in cells(line)]
            ci = next((k for k, h in enumerate(head) if h.startswith("claim")), None)
            vi = head.index("verdict") if "verdict" in head else None
            if ci is None or vi is None:
                continue
            bi = head.index("between") if "between" in head else None
            for row in lines[i + 2:]:
                if not row.startswith("|"):
                    break
                c = cells(row)
                claim = c[ci] + (f" ({c[bi]})" if bi is not None else "")
                out.append((claim, c[vi]))
    return out


def table(figures_dir):
    summary = ["| figure | claims | " + " | ".join(KINDS) + " |", "|---|---|" + "---|" * len(KINDS)]
    detail = ["| figure | claim (paper) | verdict |", "|---|---|---|"]
    total = {k: 0 for k in KINDS}
    for fig, files in SOURCES:
        n = {k: 0 for k in KINDS}
        for rel in files:
            path = os.path.join(figures_dir, rel)
            if not os.path.exists(path):  # a partial copy of figures/ (the grid's smoke test): no claims there
                continue
            for claim, v in claims_of(path):
                try:
                    n[kind(v)] += 1
                except ValueError as e:
                    raise SystemExit(f"error: {path}: claim {claim!r}: {e}")
                detail.append(f"| {fig} | {claim} | {v} |")
        for k in KINDS:
            total[k] += n[k]
        summary.append(f"| {fig} | {sum(n.values())} | " + " | ".join(str(n[k]) for k in KINDS) + " |")
    summary.append(f"| all | {sum(total.values())} | " + " | ".join(str(total[k]) for k in KINDS) + " |")
    return ("Collected by `figures/tools/verdicts.py` from the claims tables of each figure's results.md "
            "(the rules and the numbers behind each verdict are there).\n\n" + "\n".join(summary) + "\n\n"
            + "\n".join(detail) + "\n")


def main():
    print(write(sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(HERE)))


def write(figures_dir):
    """Rewrites FIGURES_DIR/verdicts.md (the figure scripts call this after writing their claims)."""
    path = os.path.join(figures_dir, "verdicts.md")
    text = table(figures_dir)
    if not os.path.exists(path):
        with open(path, "w") as f:
            f.write("# The paper's claims: verdicts per figure\n\n" + BEGIN + "\n" + END + "\n")
    sys.path.insert(0, HERE)
    from tables import write_between_markers
    write_between_markers(path, BEGIN, END, text)
    return text


if __name__ == "__main__":
    main()
