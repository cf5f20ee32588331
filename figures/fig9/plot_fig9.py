#!/usr/bin/python3
"""Fig 9 panels: (a) dispersion relation, (b) a random start, (c) 1 + sin 4x, (d) with growth to 4 pi."""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

d = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))


def read(name):
    rows = list(csv.DictReader(open(os.path.join(d, name))))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


fig, ax = plt.subplots(1, 4, figsize=(16, 3.2))
disp = read("dispersion.csv")
ax[0].plot(disp["k"], disp["sigma"], "k")
ax[0].axhline(0, color="grey", lw=0.5)
for n in range(8, 18):
    ax[0].axvline(n / 2, color="grey", ls="--", lw=0.5)
ax[0].set_xlabel("k")
ax[0].set_ylabel("sigma / gamma")
ax[0].set_title("(a) dispersion, D_A/g = 0.01, D_I/g = 0.1")
for a, name, title in ((ax[1], "random_1.csv", "(b) random start"), (ax[2], "sin4.csv", "(c) 1 + sin 4x"),
                       (ax[3], "sin4_grown.csv", "(d) 1 + sin 4x, L: 2pi -> 4pi")):
    p = read(name)
    a.plot(p["x"], p["A"], "r", label="A")
    a.plot(p["x"], p["I"], "b", label="I")
    a.set_xlabel("x")
    a.set_title(title)
ax[1].legend()
fig.tight_layout()
fig.savefig(os.path.join(d, "fig9.png"), dpi=80)
print("wrote", os.path.join(d, "fig9.png"))
