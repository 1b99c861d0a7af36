#!/usr/bin/python3
"""The field's usual way of rendering a stick-figure video: a matplotlib 3-D animation written
through ffmpeg (libx264, yuv420p, 60 fps). Renders the same 240-frame motion as
bench/bench_render.cpp and prints frames per second, for a side-by-side comparison.

Usage: /usr/bin/python3 scripts/bench_render_matplotlib.py [MOTION.npy] [--preset medium]
(needs Debian's python3-matplotlib and ffmpeg; bench_render writes /tmp/natlab-bench-motion.npy)
"""
import argparse
import os
import tempfile
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.animation as animation  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

PARENTS = [-1, 0, 1, 2, 3, 0, 5, 6, 7, 0, 9, 10, 11, 10, 13, 14, 15, 10, 17, 18, 19]


def render(motion, width, height, path, preset):
    dpi = 100
    fig = plt.figure(figsize=(width / dpi, height / dpi), dpi=dpi, facecolor="black")
    ax = fig.add_subplot(111, projection="3d", facecolor="black")
    ax.set_axis_off()
    lines = [ax.plot([], [], [], color="white", linewidth=4)[0] for j in range(1, len(PARENTS))]

    def update(f):
        p = motion[f]
        root = p[0]
        ax.set_xlim(root[0] - 1, root[0] + 1)
        ax.set_ylim(root[2] - 1, root[2] + 1)
        ax.set_zlim(0, 2)
        for line, j in zip(lines, range(1, len(PARENTS))):
            a, b = p[PARENTS[j]], p[j]
            line.set_data([a[0], b[0]], [a[2], b[2]])
            line.set_3d_properties([a[1], b[1]])
        return lines

    ax.view_init(elev=10, azim=30)
    anim = animation.FuncAnimation(fig, update, frames=len(motion), blit=False)
    writer = animation.FFMpegWriter(fps=60, codec="libx264",
                                    extra_args=["-pix_fmt", "yuv420p", "-preset", preset, "-crf", "18"])
    t0 = time.perf_counter()
    anim.save(path, writer=writer, dpi=dpi)
    seconds = time.perf_counter() - t0
    plt.close(fig)
    return seconds


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("motion", nargs="?", default="/tmp/natlab-bench-motion.npy")
    ap.add_argument("--preset", default="medium")
    args = ap.parse_args()
    motion = np.load(args.motion)
    print(f"matplotlib {matplotlib.__version__} 3-D animation -> ffmpeg libx264 {args.preset}, "
          f"{len(motion)} frames of {args.motion}")
    for w, h in [(1280, 720), (1920, 1080)]:
        with tempfile.TemporaryDirectory() as d:
            s = render(motion, w, h, os.path.join(d, "m.mp4"), args.preset)
        print(f"{w}x{h}: {len(motion) / s:.1f} frames/s ({s:.2f} s)")


if __name__ == "__main__":
    main()
