"""Speed against mu_pp at each packing (docs/reproduction.md, Fig. 45 at one packing).

Reads the runs' reproduction.csv in the folders beside this file, adds the rows that other folders
hold (the loose beds of their own and the sandfish scene's mu_pp 0.1 point, from
docs/img/reproduction-dem-friction-tapered/ and docs/reproduction.md), and writes
speed-mupp.csv and speed-mupp.svg here:  python3 docs/img/reproduction-dem-friction-packing/plot.py
"""
import csv
import os

here = os.path.dirname(os.path.abspath(__file__))
# (series, bed phi) -> {mu_pp: v_x mm/s}
series = {}
def add(name, mu, v, phi):
    series.setdefault(name, []).append((mu, v, phi))

tapered = os.path.join(here, "..", "reproduction-dem-friction-tapered", "reproduction.csv")
own_phi = {0.05: 0.622, 0.1: 0.610, 0.2: 0.591}
for r in csv.DictReader(open(tapered)):
    if abs(float(r["mu_pb"]) - 0.27) < 1e-9:
        add("loose, each its own bed", float(r["mu_pp"]), float(r["forward_speed_mm_s"]), own_phi[float(r["mu_pp"])])
# The sandfish scene (mu_pp 0.1, mu_pb 0.27): its loose bed is the fixed-phi series' bed.
scene_v = 107.497
add("loose, each its own bed", 0.1, scene_v, 0.610)
add("loose, one bed (phi 0.610)", 0.1, scene_v, 0.610)
for folder, name, phis in [("close", "close, each its own bed", {0.05: 0.627, 0.2: 0.607}),
                           ("fixed-loose", "loose, one bed (phi 0.610)", None),
                           ("fixed-loose-high", "loose, one bed (phi 0.610)", None),
                           ("fixed-close", "close, one bed (phi 0.627)", None)]:
    for r in csv.DictReader(open(os.path.join(here, folder, "reproduction.csv"))):
        mu = float(r["mu_pp"])
        add(name, mu, float(r["forward_speed_mm_s"]), phis[mu] if phis else (0.610 if "loose" in name else 0.627))
# The close bed of mu_pp 0.05 is the fixed-close series' bed, and its own point.
close_own = [p for p in series["close, each its own bed"] if p[0] == 0.05][0]
add("close, one bed (phi 0.627)", 0.05, close_own[1], 0.627)

with open(os.path.join(here, "speed-mupp.csv"), "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["series", "mu_pp", "forward_speed_mm_s", "bed_phi"])
    for name, pts in series.items():
        for mu, v, phi in sorted(pts):
            w.writerow([name, mu, f"{v:.3f}", phi])

W, H, L, R, T, B = 760, 460, 80, 250, 40, 60
x0, x1, y0, y1 = 0.0, 0.55, 80.0, 125.0
sx = lambda x: L + (x - x0) / (x1 - x0) * (W - L - R)
sy = lambda y: H - B - (y - y0) / (y1 - y0) * (H - T - B)
colours = ["#1b9e77", "#d95f02", "#7570b3", "#e7298a"]
out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="12">',
       '<rect width="100%" height="100%" fill="white"/>',
       f'<text x="{L}" y="22" font-size="14">DEM sandfish: speed against μ_pp (μ_pb 0.27), loose and close beds</text>',
       f'<line x1="{L}" y1="{H-B}" x2="{W-R}" y2="{H-B}" stroke="black"/>',
       f'<line x1="{L}" y1="{T}" x2="{L}" y2="{H-B}" stroke="black"/>']
for x in [0.0, 0.1, 0.2, 0.3, 0.4, 0.5]:
    out.append(f'<line x1="{sx(x):.1f}" y1="{H-B}" x2="{sx(x):.1f}" y2="{H-B+5}" stroke="black"/><text x="{sx(x):.1f}" y="{H-B+20}" text-anchor="middle">{x:g}</text>')
for y in range(80, 126, 10):
    out.append(f'<line x1="{L-5}" y1="{sy(y):.1f}" x2="{L}" y2="{sy(y):.1f}" stroke="black"/><text x="{L-8}" y="{sy(y)+4:.1f}" text-anchor="end">{y}</text>')
out.append(f'<text x="{(L + W - R) / 2}" y="{H-20}" text-anchor="middle">μ_pp</text>')
out.append(f'<text transform="translate(22,{(T + H - B) / 2}) rotate(-90)" text-anchor="middle">v_x (mm/s)</text>')
for k, (name, pts) in enumerate(series.items()):
    c = colours[k % len(colours)]
    pts = sorted(pts)
    out.append(f'<polyline fill="none" stroke="{c}" stroke-width="1.5" points="{" ".join(f"{sx(m):.1f},{sy(v):.1f}" for m, v, _ in pts)}"/>')
    for m, v, phi in pts:
        out.append(f'<circle cx="{sx(m):.1f}" cy="{sy(v):.1f}" r="3.5" fill="{c}"><title>{name}: μ_pp {m}, {v:.1f} mm/s, bed φ {phi}</title></circle>')
    yk = T + 20 + 20 * k
    out.append(f'<line x1="{W-R+15}" y1="{yk}" x2="{W-R+35}" y2="{yk}" stroke="{c}" stroke-width="2"/><text x="{W-R+40}" y="{yk+4}">{name}</text>')
out.append("</svg>")
open(os.path.join(here, "speed-mupp.svg"), "w").write("\n".join(out) + "\n")
