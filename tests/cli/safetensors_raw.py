"""The raw contents of a safetensors file for the CLI tests (no numpy, no safetensors package).

  header(path)  -> ({name: {"dtype", "shape", "data_offsets"}}, metadata dict)
  tensors(path) -> {name: the tensor's bytes}
The scripts put this folder on PYTHONPATH.
"""
import json
import struct


def _read(path):
    b = open(path, "rb").read()
    (n,) = struct.unpack("<Q", b[:8])
    h = json.loads(b[8:8 + n])
    meta = h.pop("__metadata__", {})
    return b, n, h, meta


def header(path):
    _, _, h, meta = _read(path)
    return h, meta


def tensors(path):
    b, n, h, _ = _read(path)
    return {k: b[8 + n + v["data_offsets"][0]:8 + n + v["data_offsets"][1]] for k, v in h.items()}
