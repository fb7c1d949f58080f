#!/usr/bin/python3
"""Plots docs/validation/fluidisation.csv (coupling_validation fluidisation): the frictional
pressure drop of the fixed and the free bed against the superficial velocity, with Ergun's law
at the bed's voidage and the bed's buoyant weight W.
usage: tools/plot_fluidisation.py docs/validation/fluidisation.csv docs/validation/fluidisation.png
"""
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

source, target = sys.argv[1], sys.argv[2]
lines = open(source).read().splitlines()
header = [l for l in lines if l.startswith("#")]
weight = float(re.search(r"W = ([0-9.]+) Pa", header[0]).group(1))
u_mf = float(re.search(r"U_mf from the fixed bed ([0-9.]+)", header[-1]).group(1))
data = np.genfromtxt([l for l in lines if not l.startswith("#")], delimiter=",", names=True)
u = 1e3 * data["U_m_s"]
fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(u, data["ergun_Pa"], "k-", label="Ergun (1952) at the bed's voidage")
ax.plot(u, data["fixed_bed_Pa"], "o", mfc="none", label="fixed bed (millsim)")
ax.plot(u, data["free_bed_Pa"], "s", label="free bed (millsim), mean over 0.05 s")
ax.axhline(weight, color="grey", ls="--", label="buoyant weight W")
ax.axvline(1e3 * u_mf, color="grey", ls=":", label="U_mf from the fixed bed")
ax.set_xlabel("superficial velocity U (mm/s)")
ax.set_ylabel("frictional pressure drop (Pa)")
ax.set_ylim(0, 1.6 * weight)
ax.legend(fontsize=8)
ax.set_title("2 mm glass in water, column 30 d wide", fontsize=10)
fig.tight_layout()
fig.savefig(target, dpi=120)
