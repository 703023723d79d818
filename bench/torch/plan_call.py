#!/usr/bin/python3
"""The plan call in PyTorch eager: what a user would run instead of prism's planner.

The same computation as `prism bench plan` (common/perf/plan_bench.h), written the way a PyTorch user
writes it, over the same safetensors files (models/<task>/wm.safetensors, prior.safetensors):
encode the observation, run the prior head and the product-of-Gaussians fusion (methods with a
prior), then J iterations of MPPI or CEM with K candidates rolled through the predictor, scored by
the squared distance of the final embedding to the goal's. One thread (torch.set_num_threads(1)).

  plan_call.py time  --models models/pusht --method prism_mppi --K 128 [--calls 30 --warmup 3] [--planner JSON]
  plan_call.py check --trace trace.safetensors   (a file from `prism bench trace --models DIR ...`)

`time` prints JSON (ms_per_plan_median, p90, min). `check` replays prism's recorded plan call: it
encodes the same images, rebuilds the initial distribution, scores every iteration's candidates and
applies the update, and compares each with prism's (relative to the largest magnitude of each
quantity); it prints JSON and exits 1 if any error exceeds --tolerance (1e-4).

Needs Debian's python3-torch (bench/torch-compare installs it); the build and the tests never do.
"""
import argparse
import json
import math
import statistics
import struct
import sys
import time

import numpy as np
import torch
import torch.nn.functional as F

PLANNER_DEFAULTS = dict(iterations=30, horizon=5, action_block=5, samples=128, temperature=0.5, topk=30,
                        sigma_pi=1.0, sigma_floor=0.05, prior_scale=1.0)
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
INIT_MODE = {"mppi": "none", "cem": "none", "mppi_warm": "warm_start", "prism_mppi": "pog", "prism_cem": "pog"}
OPTIMIZER = {"mppi": "mppi", "mppi_warm": "mppi", "prism_mppi": "mppi", "cem": "cem", "prism_cem": "cem"}


def read_safetensors(path):
    """Returns ({name: float32 tensor}, metadata) from a safetensors file (F32 tensors only)."""
    with open(path, "rb") as f:
        data = f.read()
    (n,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8:8 + n])
    meta = header.pop("__metadata__", {})
    base = 8 + n
    tensors = {}
    for name, info in header.items():
        if info["dtype"] != "F32":
            raise ValueError(f"{path}: tensor {name} is {info['dtype']}, expected F32")
        lo, hi = info["data_offsets"]
        arr = np.frombuffer(data, dtype="<f4", count=(hi - lo) // 4, offset=base + lo).reshape(info["shape"])
        tensors[name] = torch.from_numpy(arr.copy())
    return tensors, meta


class WorldModel(torch.nn.Module):
    """Encoder h, projector, action encoder and predictor f, with prism's tensor names (world_model.h)."""

    def __init__(self, path):
        super().__init__()
        t, meta = read_safetensors(path)
        c = json.loads(meta["config"])
        self.c = c
        self.t = t
        act = {"silu": F.silu, "gelu": F.gelu, "relu": F.relu}[c.get("encoder_activation", "silu")]
        self.enc_act = act
        self.mean = torch.tensor(IMAGENET_MEAN).view(1, 3, 1, 1)
        self.std = torch.tensor(IMAGENET_STD).view(1, 3, 1, 1)

    def encode(self, image_hwc_uint8):
        c, t = self.c, self.t
        x = image_hwc_uint8.permute(2, 0, 1).unsqueeze(0).float() / 255.0
        x = (x - self.mean) / self.std
        for i in range(len(c["encoder_channels"])):
            p = f"encoder.convs.{i}"
            x = F.conv2d(x, t[p + ".weight"], t[p + ".bias"], stride=c["encoder_stride"], padding=c.get("encoder_padding", 1))
            b = f"encoder.bns.{i}"
            x = F.batch_norm(x, t[b + ".running_mean"], t[b + ".running_var"], t[b + ".weight"], t[b + ".bias"], False)
            x = self.enc_act(x)
        x = torch.flatten(x, 1)
        x = F.linear(x, t["encoder.fc.weight"], t["encoder.fc.bias"])
        x = F.linear(x, t["projector.0.weight"], t["projector.0.bias"])
        x = F.batch_norm(x, t["projector.1.running_mean"], t["projector.1.running_var"], t["projector.1.weight"],
                         t["projector.1.bias"], False)
        x = F.gelu(x)
        return F.linear(x, t["projector.3.weight"], t["projector.3.bias"])[0]

    def rollout(self, history, candidates):
        """history: (h*D,); candidates: (K, H*B*A) -> final embeddings (K, D)."""
        c, t = self.c, self.t
        d, h = c["embed_dim"], c["history"]
        k = candidates.shape[0]
        block = c["action_block"] * c["action_dim"]
        horizon = candidates.shape[1] // block
        a = candidates.reshape(k, horizon, block)
        e = F.linear(F.silu(F.linear(a, t["action_encoder.0.weight"], t["action_encoder.0.bias"])),
                     t["action_encoder.2.weight"], t["action_encoder.2.bias"])  # (K, H, E)
        window = history.view(1, h, d).expand(k, h, d)
        for s in range(horizon):
            x = torch.cat([window.reshape(k, h * d), e[:, s]], dim=1)
            for i in range(c["predictor_depth"]):
                p = f"predictor.blocks.{i}"
                x = F.linear(x, t[p + ".fc.weight"], t[p + ".fc.bias"])
                x = F.layer_norm(x, (x.shape[1],), t[p + ".norm.weight"], t[p + ".norm.bias"], 1e-5)
                x = F.gelu(x)
            z = window[:, -1] + F.linear(x, t["predictor.out.weight"], t["predictor.out.bias"])
            window = torch.cat([window[:, 1:], z.unsqueeze(1)], dim=1)
        return window[:, -1]


class PriorHead:
    """g([z_t; z_g]) -> (mu_p, sigma_p) (prior_head.h)."""

    def __init__(self, path):
        self.t, meta = read_safetensors(path)
        self.c = json.loads(meta["config"])

    def __call__(self, z, z_goal):
        t = self.t
        x = torch.cat([z, z_goal])
        x = F.gelu(F.linear(x, t["net.0.weight"], t["net.0.bias"]))
        x = F.gelu(F.linear(x, t["net.2.weight"], t["net.2.bias"]))
        x = F.linear(x, t["net.4.weight"], t["net.4.bias"])
        n = x.shape[0] // 2
        return x[:n], F.softplus(x[n:]) + self.c.get("sigma_min", 0.05)


def initial_distribution(method, cfg, n, prior):
    mean, std = torch.zeros(n), torch.full((n,), float(cfg["sigma_pi"]))
    mode = INIT_MODE[method]
    if mode == "none":
        return mean, std
    mu_p, sigma_p = prior
    if mode == "warm_start":
        return mu_p.clone(), std
    tau_pi, tau_p = std.pow(-2), (cfg["prior_scale"] * sigma_p).pow(-2)
    var = 1.0 / (tau_pi + tau_p)
    return var * (tau_pi * mean + tau_p * mu_p), var.sqrt().clamp_min(cfg["sigma_floor"])


def lowest(costs, topk):
    k = costs.shape[0] if topk <= 0 or topk > costs.shape[0] else topk
    c = torch.nan_to_num(costs, nan=float("inf"))
    return torch.topk(c, k, largest=False, sorted=True).indices


def update(method, cfg, candidates, costs, std):
    """One iteration's new (mean, std) from candidates (K, N) and their costs (K,)."""
    idx = lowest(costs, cfg["topk"])
    elite = candidates[idx]
    if OPTIMIZER[method] == "mppi":
        w = torch.exp(-(costs[idx] - costs[idx[0]]) / cfg["temperature"])
        return (w.unsqueeze(1) * elite).sum(0) / w.sum(), std
    mean = elite.mean(0)
    if elite.shape[0] > 1:
        return mean, elite.std(0, unbiased=True).clamp_min(cfg["sigma_floor"])
    return mean, torch.full_like(std, cfg["sigma_floor"])


def cost(wm, history, goal, candidates):
    return (wm.rollout(history, candidates) - goal).pow(2).sum(1)


def plan_call(wm, prior, method, cfg, obs, goal):
    """One timed plan call: encode, prior + fusion, J iterations; returns the plan."""
    z = wm.encode(obs)
    history = z.repeat(wm.c["history"])
    n = cfg["horizon"] * cfg["action_block"] * wm.c["action_dim"]
    p = prior(z, goal) if INIT_MODE[method] != "none" else None
    mean, std = initial_distribution(method, cfg, n, p)
    k = cfg["samples"]
    for _ in range(cfg["iterations"]):
        cand = mean + std * torch.randn(k, n)
        cand[0] = mean
        mean, std = update(method, cfg, cand, cost(wm, history, goal, cand), std)
    return mean


def load(models, method):
    wm = WorldModel(models + "/wm.safetensors")
    prior = PriorHead(models + "/prior.safetensors") if INIT_MODE[method] != "none" else None
    return wm, prior


def cmd_time(a):
    cfg = dict(PLANNER_DEFAULTS, **json.loads(a.planner or "{}"))
    cfg["samples"] = a.K
    wm, prior = load(a.models, a.method)
    g = torch.Generator().manual_seed(a.seed)
    p = wm.c["image_size"]
    rand_image = lambda: torch.randint(0, 256, (p, p, 3), generator=g, dtype=torch.uint8)
    times = []
    with torch.inference_mode():
        goal = wm.encode(rand_image())
        for i in range(a.warmup + a.calls):
            obs = rand_image()
            t0 = time.perf_counter()
            plan_call(wm, prior, a.method, cfg, obs, goal)
            dt = (time.perf_counter() - t0) * 1e3
            if i >= a.warmup:
                times.append(dt)
    times.sort()
    print(json.dumps({"implementation": "pytorch-eager", "torch": torch.__version__, "threads": torch.get_num_threads(),
                      "models": a.models, "method": a.method, "K": a.K, "J": cfg["iterations"], "calls": a.calls,
                      "ms_per_plan_median": statistics.median(times),
                      "ms_per_plan_p90": times[min(len(times) - 1, int(math.ceil(0.9 * (len(times) - 1))))],
                      "ms_per_plan_min": times[0]}))


def rel(a, b):
    """max |a - b| relative to the largest magnitude of b."""
    scale = float(b.abs().max())
    return float((a - b).abs().max()) / (scale if scale > 0 else 1.0)


def cmd_check(a):
    t, meta = read_safetensors(a.trace)
    if meta.get("format") != "prism-plan-trace-v1":
        sys.exit(f"{a.trace}: not a prism plan trace (format {meta.get('format')!r})")
    info = json.loads(meta["trace"])
    if not info.get("models"):
        sys.exit(f"{a.trace}: traced with random models; record it with `prism bench trace --models DIR`")
    method = info["method"]
    cfg = dict(PLANNER_DEFAULTS, **{k: v for k, v in info["planner"].items() if k in PLANNER_DEFAULTS})
    wm, prior = load(info["models"], method)
    d = wm.c["embed_dim"]
    err = {}
    with torch.inference_mode():
        z = wm.encode(t["obs"].to(torch.uint8))
        goal = wm.encode(t["goal_image"].to(torch.uint8))
        err["z"] = rel(z, t["history"][-d:])
        err["goal"] = rel(goal, t["goal"])
        # From here on prism's embeddings are used, so each check isolates one stage.
        history, goal = t["history"], t["goal"]
        n = t["plan"].shape[0]
        p = prior(history[-d:], goal) if INIT_MODE[method] != "none" else None
        mean, std = initial_distribution(method, cfg, n, p)
        err["init_mean"] = rel(mean, t["init_mean"])
        err["init_std"] = rel(std, t["init_std"])
        cands, costs = t["candidates"], t["costs"]
        err["costs"], err["mean"] = 0.0, 0.0
        std = t["init_std"]
        for j in range(cands.shape[0]):
            c = cost(wm, history, goal, cands[j])
            err["costs"] = max(err["costs"], rel(c, costs[j]))
            mean, std = update(method, cfg, cands[j], costs[j], std)  # prism's costs: the update alone
            target = cands[j + 1][0] if j + 1 < cands.shape[0] else t["plan"]
            err["mean"] = max(err["mean"], rel(mean, target))
    ok = all(v <= a.tolerance for v in err.values())
    print(json.dumps({"trace": a.trace, "method": method, "K": info["K"], "J": info["J"], "tolerance": a.tolerance,
                      "max_relative_error": err, "ok": ok}))
    sys.exit(0 if ok else 1)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    tp = sub.add_parser("time", help="time plan calls (one thread), print JSON")
    tp.add_argument("--models", required=True, help="directory with wm.safetensors and prior.safetensors")
    tp.add_argument("--method", default="prism_mppi", choices=sorted(INIT_MODE))
    tp.add_argument("--K", type=int, default=128)
    tp.add_argument("--calls", type=int, default=30)
    tp.add_argument("--warmup", type=int, default=3)
    tp.add_argument("--planner", help="planner overrides as JSON, as `prism bench plan --planner`")
    tp.add_argument("--seed", type=int, default=0)
    cp = sub.add_parser("check", help="replay a `prism bench trace` file and compare")
    cp.add_argument("--trace", required=True)
    cp.add_argument("--tolerance", type=float, default=1e-4)
    a = ap.parse_args()
    torch.set_num_threads(1)
    {"time": cmd_time, "check": cmd_check}[a.cmd](a)


if __name__ == "__main__":
    main()
