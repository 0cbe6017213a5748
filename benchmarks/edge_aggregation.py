"""Forward + backward time of the ``edge`` aggregation (``sb3_magac.common.graph.aggregate_edges``) against
the masked form it replaced, in the same process (the ratio is the figure; both give the same numbers).

    python benchmarks/edge_aggregation.py [--batch 256] [--width 128] [--agents 3 10] [--reps 50] [--threads 1]
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

import torch as th
from timing import best_ms
from torch import nn

from sb3_magac.common.graph import aggregate_edges


def masked(senders: th.Tensor, receivers: th.Tensor, act: nn.Module) -> th.Tensor:
    """The form before: every pair, the diagonal masked to zero, then the mean over j != i."""
    n = senders.shape[1]
    pairs = act(senders.unsqueeze(1) + receivers.unsqueeze(2))
    eye = th.eye(n, dtype=th.bool, device=senders.device).unsqueeze(-1)
    return pairs.masked_fill(eye, 0.0).sum(dim=2) / (n - 1)


def ms(fn: Callable[..., th.Tensor], senders: th.Tensor, receivers: th.Tensor, act: nn.Module, reps: int) -> float:
    """Milliseconds per forward + backward pass: the best of three means over ``reps`` passes."""
    return best_ms(lambda: fn(senders, receivers, act).sum().backward(), reps)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--batch", type=int, default=256)
    ap.add_argument("--width", type=int, default=128)
    ap.add_argument("--agents", type=int, nargs="+", default=[3, 10])
    ap.add_argument("--reps", type=int, default=50)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    th.set_num_threads(args.threads)
    act = nn.ReLU()
    print(f"batch {args.batch}, width {args.width}, {args.threads} thread(s), best of 3 x {args.reps}")
    print("| N | masked ms | aggregate_edges ms | speed-up | max abs diff |\n|---:|---:|---:|---:|---:|")
    for n in args.agents:
        s = th.randn(args.batch, n, args.width, requires_grad=True)
        r = th.randn(args.batch, n, args.width, requires_grad=True)
        diff = (masked(s, r, act) - aggregate_edges(s, r, act)).abs().max().item()
        ms(masked, s, r, act, 5), ms(aggregate_edges, s, r, act, 5)  # warm-up
        old, new = ms(masked, s, r, act, args.reps), ms(aggregate_edges, s, r, act, args.reps)
        print(f"| {n} | {old:.2f} | {new:.2f} | {old / new:.2f}x | {diff:.1e} |")


if __name__ == "__main__":
    main()
