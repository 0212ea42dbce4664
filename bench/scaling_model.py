#!/usr/bin/env python3
"""A model of voxflow-mpi's frame time for many ranks (docs/scaling.md), from per-sample render
cost and per-pixel compositing cost measured on one machine, with its assumptions as options.
Prints a Markdown table.

  bench/scaling_model.py [--rate 4e7] [--composite-us 0.105] [--image 2048] ...
"""
import argparse
import math


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rate", type=float, default=4.0e7,
                    help="samples per second of one rank (default: one llvmpipe thread, measured)")
    ap.add_argument("--composite-us", type=float, default=0.105,
                    help="microseconds to composite one pixel of one partial (measured: 512² in "
                         "27.6 ms on one rank)")
    ap.add_argument("--image", type=int, default=2048, help="picture side in pixels")
    ap.add_argument("--latency-us", type=float, default=2.0, help="per message")
    ap.add_argument("--bandwidth", type=float, default=10e9, help="bytes per second per link")
    ap.add_argument("--imbalance", type=float, default=1.2,
                    help="slowest rank's samples over the mean")
    ap.add_argument("--radix", type=int, default=8, help="k of radix-k")
    ap.add_argument("--bytes-per-voxel", type=int, default=2)
    ap.add_argument("--volumes", default="2048,4096,8192")
    ap.add_argument("--ranks", default="16,64,256,1024")
    a = ap.parse_args()
    P = a.image * a.image
    print(f"Model: {a.image}² picture, one ray per pixel through D voxels at one sample per voxel "
          f"(S = P·D samples), {a.rate:.3g} samples/s a rank, imbalance {a.imbalance}, "
          f"{a.composite_us} µs a composited pixel, {a.latency_us} µs a message, "
          f"{a.bandwidth / 1e9:g} GB/s, {a.bytes_per_voxel} bytes a voxel.\n")
    print("| volume | ranks | volume a rank | render | direct send | radix-%d | gather (RGBA8) | frame (radix-%d) |"
          % (a.radix, a.radix))
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for D in [int(v) for v in a.volumes.split(",")]:
        for N in [int(n) for n in a.ranks.split(",")]:
            render = P * D / (N * a.rate) * a.imbalance
            # A piece of 1/N of the volume covers about N^(-2/3) of the picture; each pixel of
            # a strip is composited from the partials that cover it, about N^(1/3) of them.
            footprint = P * N ** (-2.0 / 3.0)
            work = a.composite_us * 1e-6 * footprint
            wire = 16 * footprint / a.bandwidth
            direct = a.latency_us * 1e-6 * (N - 1) + wire + work
            rounds = max(1, math.ceil(math.log(N, a.radix)))
            radix = a.latency_us * 1e-6 * (a.radix - 1) * rounds + wire + work
            gather = 4 * P / a.bandwidth
            frame = render + radix + gather
            per_rank = D ** 3 * a.bytes_per_voxel / N / 2 ** 30
            print(f"| {D}³ | {N} | {per_rank:.2f} GiB | {render * 1e3:.1f} ms | {direct * 1e3:.1f} ms "
                  f"| {radix * 1e3:.1f} ms | {gather * 1e3:.1f} ms | {frame * 1e3:.0f} ms |")


if __name__ == "__main__":
    main()
