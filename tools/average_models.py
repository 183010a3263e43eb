#!/usr/bin/env python3
"""Averages the weights of model files of one training run (stochastic weight averaging over
the epochs `train --keep-epochs` wrote), for docs/robustness.md, "Choosing and averaging epochs".

    tools/average_models.py OUT.safetensors M.epoch21.safetensors M.epoch22.safetensors ...

Every tensor but the normalisation (`norm.*`, the same in every epoch of a run) becomes the mean
of the inputs'; the header, with the metadata, is the first input's. Standard library only: a
safetensors file is an 8-byte little-endian header length, a JSON header and raw tensors.
"""
import json
import struct
import sys
from array import array


def read(path):
    try:
        data = open(path, "rb").read()
        (length,) = struct.unpack("<Q", data[:8])
        header = json.loads(data[8 : 8 + length])
    except (OSError, struct.error, ValueError) as e:
        sys.exit(f"{path}: not a readable model file ({e})")
    return header, data[: 8 + length], data[8 + length :]


def tensors(header, body):
    for name, info in header.items():
        if name == "__metadata__" or name.startswith("norm."):
            continue
        if info["dtype"] != "F32":
            sys.exit(f"{name}: only F32 tensors are averaged, not {info['dtype']}")
        start, end = info["data_offsets"]
        values = array("f")
        values.frombytes(body[start:end])
        yield name, (start, end), values


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    out, inputs = sys.argv[1], sys.argv[2:]
    first_header, head, body = read(inputs[0])
    sums = {name: [0.0] * len(v) for name, _, v in tensors(first_header, body)}
    for path in inputs:
        header, _, data = read(path)
        if {k: v["shape"] for k, v in header.items() if k != "__metadata__"} != {
            k: v["shape"] for k, v in first_header.items() if k != "__metadata__"
        }:
            sys.exit(f"{path}: not the same network as {inputs[0]}")
        for name, _, values in tensors(header, data):
            total = sums[name]
            for i, x in enumerate(values):
                total[i] += x
    averaged = bytearray(body)
    for name, (start, end), _ in tensors(first_header, body):
        averaged[start:end] = array("f", [x / len(inputs) for x in sums[name]]).tobytes()
    try:
        with open(out, "xb") as f:  # never overwrite
            f.write(head + bytes(averaged))
    except FileExistsError:
        sys.exit(f"{out} exists: not overwritten")


if __name__ == "__main__":
    main()
