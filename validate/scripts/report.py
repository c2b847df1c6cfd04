#!/usr/bin/env python3
"""The figures and the page of a chutelab validation report.

chutelab validate writes report_data.json (every number) and this script into REPORT_DIR, then
runs `python3 report.py REPORT_DIR`, which draws the figures with matplotlib (PNG beside the
page, and embedded in it) and writes index.html. Re-run it to redraw after editing it.
Figures mirror the thesis' (Shirsath 2015); line styles and markers tell the series apart and
the maps use cividis, so the report reads in gray too.
"""
import base64
import html
import io
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

STYLE = {
    "DEM": dict(color="black", linestyle="-", marker=None),
    "DEM (sensor-like)": dict(color="black", linestyle="-", marker=None),
    "PIV": dict(color="tab:blue", linestyle="--", marker="o", markersize=3),
    "PTV": dict(color="tab:orange", linestyle=":", marker="s", markersize=3),
    "PTV (sensor-like)": dict(color="tab:orange", linestyle=":", marker="s", markersize=3),
}


def values(a, scale=1.0):
    return [math.nan if v is None else v * scale for v in a]


def plot_series(ax, s, scale=1.0, x_key="x"):
    style = dict(STYLE.get(s["label"], dict(linestyle="-.", marker="^", markersize=3)))
    y = values(s["value"], scale)
    x = s[x_key]
    ax.plot(x, y, label=s["label"], **style)
    sig = s.get("sigma") or []
    if sig and any(v is not None for v in sig):
        sd = values(sig, scale)
        lo = [a - 2 * b for a, b in zip(y, sd)]
        hi = [a + 2 * b for a, b in zip(y, sd)]
        ax.fill_between(x, lo, hi, color=style.get("color", "gray"), alpha=0.2, linewidth=0)


def save(fig, name, out_dir):
    path = os.path.join(out_dir, name)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    with open(path, "rb") as f:
        return base64.b64encode(f.read()).decode("ascii")


def shared_legend(fig, axes):
    """One legend for the figure, naming every series of every panel once."""
    seen = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            seen.setdefault(label, handle)
    if seen:
        fig.legend(list(seen.values()), list(seen.keys()), loc="upper center",
                   ncol=len(seen), fontsize=8, bbox_to_anchor=(0.5, 1.08))


def figure_profiles(data, key, ylabel, scale, name, out_dir):
    panels = data["profiles"][key]
    half = data["chute"]["width_m"] / 2
    fig, axes = plt.subplots(1, len(panels), figsize=(3.2 * len(panels), 3.0), sharey=True,
                             squeeze=False)
    axes = list(axes[0])
    for ax, panel in zip(axes, panels):
        for s in panel["series"]:
            plot_series(ax, s, scale)
        ax.set_title("z = %.1f m" % panel["z"])
        ax.set_xlabel("x across the chute (m)")
        ax.set_xlim(-half, half)
        if not panel["series"]:
            ax.text(0.5, 0.5, "no measurement\nat this z", ha="center", va="center",
                    transform=ax.transAxes)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(ylabel)
    shared_legend(fig, axes)
    return save(fig, name, out_dir)


def figure_along(data, out_dir):
    panels = data["along"]
    fig, axes = plt.subplots(1, len(panels), figsize=(3.6 * len(panels), 3.0), sharey=True)
    for ax, panel in zip(axes, panels):
        for s in panel["series"]:
            plot_series(ax, s, 1e3, "z")
        if panel["rig"]:
            z = [r["z"] for r in panel["rig"]]
            h = [r["value"] * 1e3 for r in panel["rig"]]
            e = [2e3 * (r["sigma"] or 0.0) for r in panel["rig"]]
            ax.errorbar(z, h, yerr=e, fmt="D", color="tab:green", label="rig sensors")
        ax.set_title("x = %.3f m" % panel["x"])
        ax.set_xlabel("z along the chute (m)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("bed height (mm)")
    shared_legend(fig, axes)
    return save(fig, "bed_height_along.png", out_dir)


def figure_cross_section(data, out_dir):
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    for s in data["cross_section"]["series"]:
        plot_series(ax, s, 1.0, "z")
    for k, p in enumerate(data["cross_section"]["particle"]):
        ax.plot(p["z"], p["value"], linestyle="none", marker="x" if k == 0 else "+",
                color="dimgray" if k == 0 else "darkgray",
                markevery=max(1, len(p["z"]) // 25), label=p["label"])
    ax.set_xlabel("z along the chute (m)")
    ax.set_ylabel("cross-section averaged\nstreamwise surface velocity (m/s)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=2)
    return save(fig, "streamwise_velocity_along.png", out_dir)


def figure_depthwise(data, out_dir):
    panels = data["depthwise"]
    fig, axes = plt.subplots(1, len(panels), figsize=(3.6 * len(panels), 3.0), sharey=True)
    for ax, panel in zip(axes, panels):
        for s in panel["series"]:
            style = dict(STYLE.get(s["source"], {}))
            y = values(s["value"], 1e3)
            ax.plot(s["z"], y, label=s["label"], **style)
            sig = s.get("sigma") or []
            if sig and any(v is not None for v in sig):
                sd = values(sig, 1e3)
                ax.fill_between(s["z"], [a - 2 * b for a, b in zip(y, sd)],
                                [a + 2 * b for a, b in zip(y, sd)],
                                color=style.get("color", "gray"), alpha=0.2, linewidth=0)
        ax.axhline(0.0, color="gray", linewidth=0.5)
        ax.set_title("x = %.3f m" % panel["x"])
        ax.set_xlabel("z along the chute (m)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_ylabel("depthwise surface velocity vy (mm/s)")
    return save(fig, "depthwise_velocity_along.png", out_dir)


def figure_maps(data, out_dir):
    maps = data["maps"]
    # One colour scale per quantity, so that the model's map and a measurement's compare.
    limits = {}
    for m in maps:
        v = [x for x in m["values"] if x is not None]
        if v:
            lo, hi = limits.get(m["unit"], (min(v), max(v)))
            limits[m["unit"]] = (min(lo, min(v)), max(hi, max(v)))
    fig, axes = plt.subplots(len(maps), 1, figsize=(8.0, 1.9 * len(maps) + 0.6), sharex=True,
                             squeeze=False)
    axes = list(axes[:, 0])
    for ax, m in zip(axes, maps):
        nz, nx = len(m["z"]), len(m["x"])
        scale = 1e3 if m["unit"] == "m" else 1.0
        unit = "mm" if m["unit"] == "m" else m["unit"]
        grid = [[math.nan] * nz for _ in range(nx)]
        v = values(m["values"], scale)
        for iz in range(nz):
            for ix in range(nx):
                grid[ix][iz] = v[iz * nx + ix]
        dz = (m["z"][-1] - m["z"][0]) / max(1, nz - 1)
        dx = (m["x"][-1] - m["x"][0]) / max(1, nx - 1) if nx > 1 else 0.01
        extent = [m["z"][0] - dz / 2, m["z"][-1] + dz / 2, m["x"][0] - dx / 2, m["x"][-1] + dx / 2]
        lo, hi = limits.get(m["unit"], (0.0, 1.0))
        im = ax.imshow(grid, origin="lower", aspect="auto", extent=extent, cmap="cividis",
                       interpolation="nearest", vmin=lo * scale, vmax=hi * scale)
        fig.colorbar(im, ax=ax, label=unit, pad=0.01)
        ax.set_title(m["label"] + " (blank: no value)", fontsize=9)
        ax.set_ylabel("x (m)")
    axes[-1].set_xlabel("z along the chute (m)")
    fig.tight_layout()
    return save(fig, "maps.png", out_dir)


def fmt(v, scale=1.0, digits=3):
    return "n/a" if v is None else "%.*g" % (digits, v * scale)


def page(data, figures):
    c = data["chute"]
    w = data["dem_window"]
    out = []
    out.append("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
               "<title>chutelab validation report</title><style>"
               "body{font-family:sans-serif;max-width:70em;margin:2em auto;padding:0 1em;color:#222}"
               "table{border-collapse:collapse;font-size:0.85em}td,th{border:1px solid #bbb;"
               "padding:0.2em 0.5em;text-align:right}th{background:#eee}td.l{text-align:left}"
               "figure{margin:1.5em 0}img{max-width:100%}figcaption{font-size:0.9em;color:#444}"
               "pre{white-space:pre-wrap;font-size:0.8em;background:#f6f6f6;padding:0.5em}"
               ".bad{color:#a00}</style></head><body>")
    out.append("<h1>Validation report</h1>")
    out.append("<p>Chute %.3g m long, %.3g m wide, inclined at %.3g&deg;, rotating at %.3g rpm "
               "(axis at z = %.3g m); beads of %.3g mm. The DEM is averaged over t = %.4g&ndash;%.4g s%s. "
               "Made by %s.</p>" % (c["length_m"], c["width_m"], c["inclination_deg"],
                                     c["omega_rpm"], c["z_axis_m"], c["diameter_m"] * 1e3,
                                     w["t0_s"], w["t1_s"],
                                     (" (the window given, not tested for steadiness: fed %.3g kg/s, "
                                      "drained %.3g kg/s over it)" % (w["fed_kg_s"] or math.nan,
                                                                    w["drained_kg_s"] or math.nan))
                                     if w.get("window_given") else
                                     "" if w["steady"] else
                                     " (<b>not found steady</b>: the second half of the run)",
                                     html.escape(data["chutelab_version"])))
    out.append("<h2>Where measurement and model disagree</h2><ul>")
    for cmp in data["comparisons"]:
        m = cmp["metrics"]
        bad = m["compared"] == 0 or (m["within_2sigma"] is not None and m["within_2sigma"] < 0.9) \
            or (m["within_2sigma"] is None and m["reference_mean"] and m["rms"] is not None
                and abs(m["rms"] / m["reference_mean"]) > 0.1)
        out.append("<li%s>%s</li>" % (" class='bad'" if bad else "", html.escape(cmp["verdict"])))
    out.append("</ul><p>Red: the difference exceeds the stated uncertainty (fewer than 90 % of "
               "the columns within 2&sigma;), or, without an uncertainty, its RMS exceeds 10 % of "
               "the mean. The DEM's surface is its six topmost particles per 5 &times; 6 mm column "
               "(&sect;3.3) and its bed height 2&middot;COM &minus; d/2 (&sect;4.5); PIV sees the "
               "top of the bed, PTV the tracers at every depth it can see.</p>")
    if data.get("piv_outside_chute"):
        out.append("<p>%d PIV columns outside the chute (beyond its end or walls, in the camera's "
                   "view) are left out.</p>" % data["piv_outside_chute"])
    out.append("<h2>Metrics</h2><table><tr><th>quantity</th><th>measured</th><th>reference</th>"
               "<th>columns</th><th>bias</th><th>RMS</th><th>max |diff|</th><th>mean &sigma;</th>"
               "<th>within 2&sigma;</th><th>masked in measured</th><th>no reference</th>"
               "<th>unit</th><th>thesis</th></tr>")
    for cmp in data["comparisons"]:
        m = cmp["metrics"]
        scale, unit = (1e3, "mm") if cmp["unit"] == "m" else (1.0, cmp["unit"])
        out.append("<tr><td class='l'>%s</td><td class='l'>%s</td><td class='l'>%s</td><td>%d</td>"
                   "<td>%s</td><td>%s</td><td>%s</td><td>%s</td><td>%s</td><td>%d</td><td>%d</td>"
                   "<td class='l'>%s</td><td class='l'>%s</td></tr>" % (
                       html.escape(cmp["quantity"]), html.escape(cmp["measured"]),
                       html.escape(cmp["reference"]), m["compared"], fmt(m["bias"], scale),
                       fmt(m["rms"], scale), fmt(m["max_abs"], scale), fmt(m["mean_sigma"], scale),
                       "n/a" if m["within_2sigma"] is None else "%.0f %%" % (100 * m["within_2sigma"]),
                       m["reference_only"], m["measured_only"], unit, html.escape(cmp["figure"])))
    out.append("</table>")
    out.append("<h2>Figures</h2>")
    for name, caption, b64 in figures:
        out.append("<figure><img src='data:image/png;base64,%s' alt='%s'>"
                   "<figcaption>%s (also <a href='%s'>%s</a>)</figcaption></figure>"
                   % (b64, html.escape(name), caption, name, name))
    out.append("<h2>Inputs</h2><table><tr><th>kind</th><th>file</th><th>made by</th>"
               "<th>created</th><th>command</th></tr>")
    for i in data["inputs"]:
        out.append("<tr><td class='l'>%s</td><td class='l'>%s</td><td class='l'>%s</td>"
                   "<td class='l'>%s</td><td class='l'>%s</td></tr>" % tuple(
                       html.escape(i[k]) for k in ("kind", "path", "version", "created_utc",
                                                   "command_line")))
    out.append("</table>")
    for i in data["inputs"]:
        if i["parameters"]:
            out.append("<details><summary>Parameters of the %s input</summary><pre>%s</pre>"
                       "</details>" % (html.escape(i["kind"]), html.escape(i["parameters"])))
    # Marks the page once every figure has loaded (or failed): a reader's browser ignores it,
    # the report's test reads it from the rendered DOM.
    out.append("<script>window.addEventListener('load',function(){var im=document.images,ok=0;"
               "for(var i=0;i<im.length;i++){if(im[i].complete&&im[i].naturalWidth>0)ok++;}"
               "document.body.setAttribute('data-figures',im.length);"
               "document.body.setAttribute('data-figures-loaded',ok);});</script>")
    out.append("</body></html>")
    return "\n".join(out)


def main():
    out_dir = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
    with open(os.path.join(out_dir, "report_data.json")) as f:
        data = json.load(f)
    figures = [
        ("surface_velocity_profiles.png",
         "Streamwise surface velocity across the width at the chute positions of Figs. 3.12, 3.13 "
         "and 4.13 (DEM: topmost particles; PIV and PTV time averages; bands: &plusmn;2&sigma;).",
         figure_profiles(data, "velocity", "streamwise surface velocity (m/s)", 1.0,
                         "surface_velocity_profiles.png", out_dir)),
        ("spanwise_velocity_profiles.png",
         "Spanwise surface velocity across the width (vx, positive towards the left wall) at "
         "the same positions, as in Figs. 3.14, 3.15 and 4.14 (bands: &plusmn;2&sigma;).",
         figure_profiles(data, "spanwise", "spanwise surface velocity (m/s)", 1.0,
                         "spanwise_velocity_profiles.png", out_dir)),
        ("bed_height_profiles.png",
         "Bed height across the width, the cross-sections of the surface plots of Figs. 2.6 "
         "and 4.11 (DEM: 2&middot;COM &minus; d/2; PTV: track "
         "density, filtered along the chute; bands: &plusmn;2&sigma;).",
         figure_profiles(data, "bed_height", "bed height (mm)", 1e3, "bed_height_profiles.png",
                         out_dir)),
        ("bed_height_along.png",
         "Bed height along the chute at the three sensor positions across the width, as in "
         "Figs. 3.10 and 4.12 (28 mm sensor footprint, &sect;3.3; diamonds: the rig's sensors "
         "when given).", figure_along(data, out_dir)),
        ("streamwise_velocity_along.png",
         "Cross-section averaged streamwise surface velocity along the chute (dry columns "
         "masked), with the single frictionless particle of eq. 2.5 started at the observed speed "
         "on the rotation axis, or at the first measured column downstream of it (the legend "
         "says where), and followed until it reaches a side wall or the chute's end, as in "
         "Fig. 2.8.", figure_cross_section(data, out_dir)),
        ("depthwise_velocity_along.png",
         "Depthwise (normal to the base) surface velocity along the chute at the left, centre "
         "and right of the chute, as in Fig. 4.15: PTV, the one method that measures it "
         "(&sect;4.6), against the DEM's topmost particles (bands: &plusmn;2&sigma;).",
         figure_depthwise(data, out_dir)),
        ("maps.png",
         "Maps of bed height and streamwise surface velocity over the chute, as the surface plots "
         "of Figs. 2.6 and 4.11 and the PIV vector plots of Fig. 2.7; one colour scale per "
         "quantity (cividis: readable in gray).",
         figure_maps(data, out_dir)),
    ]
    with open(os.path.join(out_dir, "index.html"), "w") as f:
        f.write(page(data, figures))


if __name__ == "__main__":
    main()
