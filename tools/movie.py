#!/usr/bin/python3
"""Movie 1 of the paper: one PNG per particle frame of a DEM file, discs with their true radii
coloured by frictional state (docs/physics.md §10), frame counter and strain in the title; an mp4 when
ffmpeg is installed.

usage: movie.py FILE.h5 OUTDIR [--every K] [--first I] [--last I] [--dpi D] [--fps F]
                [--no-mp4]

Writes OUTDIR/frame_00000.png ... (numbered by output frame) and, if ffmpeg is found,
OUTDIR/movie.mp4. Colours: pale blue = no contact, blue = frictionless contacts only,
red = frictional contact (|f_n| > f_rep, docs/physics.md §4), grey = wall particles. The axes are fixed
over the movie (up to the highest top-wall position), so the dilation of the layer is visible.
draw_frame() and box_figure() are also used by tools/plot_run.py for the snapshot.
"""
import os
import shutil
import subprocess
import sys

import numpy as np

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import h5schema as S  # noqa: E402

STATE_COLOURS = {0: "#c6dbef", 1: "#3c7fc0", 2: "#d62728"}
WALL_COLOUR = "#8a8a8a"


def _images(x, y, r, lx, ly, le_shift):
    """Indices and positions of the periodic images that cut the primary cell: x images always,
    y images for a periodic (Lees-Edwards) box, shifted in x by the LE offset le_shift."""
    xs, ys, idx = [x], [y], [np.arange(len(x))]
    if ly is not None:
        top = y > ly - r
        bot = y < r
        xs += [x[top] - le_shift, x[bot] + le_shift]
        ys += [y[top] - ly, y[bot] + ly]
        idx += [np.nonzero(top)[0], np.nonzero(bot)[0]]
    X, Y, I = np.concatenate(xs), np.concatenate(ys), np.concatenate(idx)
    X = X % lx
    R = r[I]
    left = X < R
    right = X > lx - R
    X = np.r_[X, X[left] + lx, X[right] - lx]
    Y = np.r_[Y, Y[left], Y[right]]
    I = np.r_[I, I[left], I[right]]
    return X, Y, I


def draw_frame(ax, fr, strain=float("nan"), legend=True, ylim=None):
    """Draw particle frame fr (a dict from h5schema.Run.frame) into ax.

    Periodic images are drawn across x = 0, l_x (and y = 0, l_y with the Lees-Edwards offset,
    box/le_shift or else strain * l_y, for a periodic box). Returns the EllipseCollection.
    """
    pos, r, kind, fric = fr["position"], np.asarray(fr["radius"], float), fr["kind"], \
        fr["frictional"]
    lx = fr["lx"]
    periodic_y = len(fr["boundary"]) > 1 and fr["boundary"][1] == "periodic"
    ly = fr["height"] if periodic_y else None
    shift = 0.0
    if periodic_y:  # Lees-Edwards offset of the image above: written, else strain * l_y
        le = fr.get("le_shift")
        shift = (le if le is not None else (strain if np.isfinite(strain) else 0.0) * ly) % lx
    y0 = pos[:, 1] % ly if periodic_y else pos[:, 1]
    X, Y, I = _images(pos[:, 0], y0, r, lx, ly, shift)
    colours = np.empty(len(r), dtype=object)
    if fric is None:
        colours[:] = STATE_COLOURS[1]
    else:
        st = np.clip(np.asarray(fric).astype(int), 0, 2)
        for s, c in STATE_COLOURS.items():
            colours[st == s] = c
    colours[np.asarray(kind) != S.KIND_MOBILE] = WALL_COLOUR
    col = EllipseCollection(2 * r[I], 2 * r[I], np.zeros(len(I)), units="xy",
                            offsets=np.c_[X, Y], offset_transform=ax.transData,
                            facecolors=list(colours[I]), edgecolors="#202020",
                            linewidths=0.15 if len(r) > 2000 else 0.3)
    ax.add_collection(col)
    ax.set_xlim(0, lx)
    if ylim is None:
        ylim = (0, ly) if periodic_y else (pos[:, 1].min() - r.max() - 0.3,
                                           pos[:, 1].max() + r.max() + 0.3)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    ax.set_xlabel(r"$x/a$")
    ax.set_ylabel(r"$y/a$")
    if legend:
        handles = [Patch(fc=STATE_COLOURS[s], ec="#202020", lw=0.5, label=S.FRICTION_STATES[s])
                   for s in (0, 1, 2)]
        if np.any(np.asarray(kind) != S.KIND_MOBILE):
            handles.append(Patch(fc=WALL_COLOUR, ec="#202020", lw=0.5, label="wall"))
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0),
                  fontsize=8, frameon=False)
    return col


def box_figure(lx, yrange, height_in=7.0, max_width_in=14.0, legend_in=1.9):
    """A figure whose axes have the aspect of the box (l_x by yrange) plus room for a legend."""
    aspect = lx / max(yrange, 1e-9)
    h = height_in
    w = h * aspect
    if w > max_width_in:
        w = max_width_in
        h = max(2.5, w / aspect)
    w = max(w, 2.0)
    fig = plt.figure(figsize=(w + legend_in + 1.0, h + 1.1))
    W, Hh = fig.get_size_inches()
    ax = fig.add_axes([0.8 / W, 0.6 / Hh, w / W, h / Hh])
    return fig, ax


def auto_dpi(fig, ax, yrange, px_per_a=4.0, lo=100, hi=300):
    """A dpi giving about px_per_a pixels per particle radius (tall layers, e.g. H/a = 400 of
    Movie 1, need more than the default), clipped to [lo, hi]."""
    h_in = ax.get_position().height * fig.get_figheight()
    return int(np.clip(px_per_a * yrange / max(h_in, 1e-3), lo, hi))


def frame_limits(run, frames):
    """Fixed y limits over the movie: from below the bottom wall to above the highest top wall."""
    lo, hi = np.inf, -np.inf
    lx = 0.0
    periodic = False
    for k in (frames[0], frames[-1]) if len(frames) > 1 else frames:
        fr = run.frame(k)
        r = np.asarray(fr["radius"], float)
        lx = max(lx, fr["lx"])
        periodic = len(fr["boundary"]) > 1 and fr["boundary"][1] == "periodic"
        if periodic:
            lo, hi = 0.0, max(hi, fr["height"])
        else:
            lo = min(lo, fr["position"][:, 1].min() - r.max() - 0.3)
            hi = max(hi, fr["position"][:, 1].max() + r.max() + 0.3)
    p = run.particles()
    if not periodic and p is not None and "box/wall_top/value" in p:
        hi = max(hi, float(np.max(p["box/wall_top/value"][()])) + 1.5)
    return lx, (lo, hi)


def main(argv):
    import argparse
    ap = argparse.ArgumentParser(description="One PNG per particle frame (Movie 1).")
    ap.add_argument("file")
    ap.add_argument("outdir")
    ap.add_argument("--every", type=int, default=1, help="use every K-th frame")
    ap.add_argument("--first", type=int, default=0)
    ap.add_argument("--last", type=int, default=None, help="last frame index (inclusive)")
    ap.add_argument("--dpi", type=int, default=0,
                    help="image resolution (default: about 4 pixels per particle radius, "
                    "100-300 dpi)")
    ap.add_argument("--fps", type=int, default=10)
    ap.add_argument("--no-mp4", action="store_true")
    a = ap.parse_args(argv)
    with S.Run(a.file) as run:
        n = run.n_frames()
        if n == 0:
            print("%s: no particle frames (/particles/all/position)" % a.file, file=sys.stderr)
            return 1
        last = n - 1 if a.last is None else min(a.last, n - 1)
        frames = list(range(max(0, a.first), last + 1, max(1, a.every)))
        os.makedirs(a.outdir, exist_ok=True)
        lx, ylim = frame_limits(run, frames)
        title_base = "%s  %s" % (os.path.basename(a.file), run.geometry)
        if run.geometry == "walls":
            title_base += r"  $H/a$=%g  $\hat P$=%g" % (run.params.get("H", np.nan), run.P_hat)
            if run.mode == "transient":
                title_base += r"  $J_i$=%g$\to J_f$=%g" % (run.params.get("J_i", np.nan),
                                                           run.params.get("J_f", np.nan))
        written = []
        for j, k in enumerate(frames):
            fr = run.frame(k)
            strain, tag = run.strain_at(fr["step"], fr["time"])
            fig, ax = box_figure(lx, ylim[1] - ylim[0])
            draw_frame(ax, fr, strain=strain, ylim=ylim)
            ax.set_title("%s\nframe %d/%d   %s$\\gamma$ = %.4g   $t$ = %.4g $t_0$"
                         % (title_base, k + 1, n, "prep " if tag else "", strain, fr["time"]),
                         fontsize=9, loc="left")
            out = os.path.join(a.outdir, "frame_%05d.png" % j)
            fig.savefig(out, dpi=a.dpi if a.dpi else auto_dpi(fig, ax, ylim[1] - ylim[0]))
            plt.close(fig)
            written.append(out)
        print("%d frames -> %s/frame_*.png" % (len(written), a.outdir))
    ff = shutil.which("ffmpeg") or ("/usr/bin/ffmpeg" if os.path.exists("/usr/bin/ffmpeg")
                                    else None)
    if ff and not a.no_mp4:
        mp4 = os.path.join(a.outdir, "movie.mp4")
        cmd = [ff, "-y", "-loglevel", "error", "-framerate", str(a.fps), "-i",
               os.path.join(a.outdir, "frame_%05d.png"), "-vf",
               "scale=trunc(iw/2)*2:trunc(ih/2)*2", "-pix_fmt", "yuv420p", mp4]
        rc = subprocess.call(cmd)
        print(("movie -> %s" % mp4) if rc == 0 else "ffmpeg failed (rc %d)" % rc)
    elif not a.no_mp4:
        print("ffmpeg not found: PNG frames only")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
