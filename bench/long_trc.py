#!/usr/bin/env python3
"""Writes a long TRC for the streaming benchmarks (bench/stream_bench.sh): the frames of a
short TRC played forwards and backwards in turn (positions stay continuous, so the
tracker sees no jump), renumbered and retimed at the short file's rate, until the
requested duration. Usage: long_trc.py SHORT.trc SECONDS OUT.trc"""
import sys


def main():
    short, seconds, out = sys.argv[1], float(sys.argv[2]), sys.argv[3]
    with open(short) as f:
        lines = f.read().split("\n")
    header, rows = lines[:5], [l for l in lines[5:] if l.strip()]
    if rows and not rows[0].split("\t")[0].isdigit():  # a blank line after the header
        rows = rows[1:]
    rate = float(header[2].split("\t")[0])
    n = int(round(seconds * rate))
    values = ["\t".join(r.split("\t")[2:]) for r in rows]
    period = 2 * len(values) - 2
    keys = header[1].split("\t")
    vals = header[2].split("\t")
    for k in ("NumFrames", "OrigNumFrames"):
        vals[keys.index(k)] = str(n)
    header[2] = "\t".join(vals)
    with open(out, "w") as f:
        f.write("\n".join(header) + "\n")
        chunk = []
        for i in range(n):
            k = i % period
            j = k if k < len(values) else period - k
            chunk.append(f"{i + 1}\t{i / rate:.10g}\t{values[j]}\n")
            if len(chunk) == 10000:
                f.write("".join(chunk))
                chunk = []
        f.write("".join(chunk))


if __name__ == "__main__":
    main()
