"""Where a one-token decoding pass goes, measured side by side in one run (CPU time of the calling thread).

    python benchmarks/decode_passes.py                # the default backbone (256 x 4 layers, 4.2M parameters), K = 5
    python benchmarks/decode_passes.py --threads 2
    python benchmarks/decode_passes.py --compile      # also the planned pass through torch.compile (about a minute)

CPU time (`time.thread_time`, median of --repeats) rather than wall time, so that another process on the same
cores does not count; torch runs on this thread alone at --threads 1. Reported:
- the pass's bounds: its FLOPs at the machine's measured matmul rate, and its weight bytes at the measured memory
  bandwidth (a one-token pass reads every weight once, so at fp32 it is memory-bound, not FLOP-bound);
- one one-token pass after the prompt, with the three caches of rynn.decoding.CachedDecoder: growing (a
  DynamicCache, the mask built from the keys), preallocated (a StaticCache and fixed buffers), planned
  (preallocated, the mask rows built once for the whole template);
- the planned pass broken down: the embedding, the mask rows, the backbone, and inside it the linear layers alone
  (the same weights applied to one token, without the layers' other work);
- a whole chunk decoded sequentially and in parallel (planned caches), and their ratio;
- with --compile, the planned pass with the backbone's forward through torch.compile (static shapes), and the
  seconds its first call took to compile.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import torch

from rynn import decoding as dec
from rynn.constants import DEFAULT_IMAGE_SIZE, SEG_ACTION
from rynn.policy import RynnPolicy
from rynn.testing import add_benchmark_args, benchmark_spec, build_tiny_checkpoint, fake_observation, torch_threads


def cpu_ms(fn: Callable[[], object], repeats: int) -> float:
    """Median CPU milliseconds of this thread per call of fn (after one warm-up call)."""
    fn()
    times = []
    for _ in range(repeats):
        start = time.thread_time()
        fn()
        times.append(time.thread_time() - start)
    return statistics.median(times) * 1e3


def machine_rates(repeats: int) -> tuple[float, float]:
    """(matmul GFLOP/s, memory GB/s) of this thread: a 512^3 matmul, and a 256 MiB copy (read + write)."""
    a, b = torch.randn(512, 512), torch.randn(512, 512)
    flops = 2 * 512 ** 3 / (cpu_ms(lambda: a @ b, repeats) / 1e3) / 1e9
    src = torch.empty(64 * 2 ** 20)  # 256 MiB of float32
    dst = torch.empty_like(src)
    bandwidth = 2 * src.numel() * 4 / (cpu_ms(lambda: dst.copy_(src), max(3, repeats // 4)) / 1e3) / 1e9
    return flops, bandwidth


def greedy(policy: RynnPolicy) -> dec.Sampler:
    return dec.action_sampler(policy.tok.vocab)


def one_token_pass(policy: RynnPolicy, obs: dict, cache: str, repeats: int) -> tuple[float, dict[str, float]]:
    """CPU ms of one one-token pass after the prompt with the given cache, and the planned pass's breakdown."""
    model = policy.model
    prompts, template = policy.tokenize(obs)
    b, p = prompts.ids.shape
    capacity = p + repeats + 2
    pos = torch.arange(capacity).expand(b, capacity)  # the prompt, then one template token a pass
    seg = torch.cat([prompts.seg, torch.full((b, capacity - p), SEG_ACTION)], dim=1)
    decoder = dec.CachedDecoder(model, b, policy.device, capacity=None if cache == "growing" else capacity)
    compile_s = 0.0
    if cache == "compiled":
        decoder.decoder = torch.compile(decoder.decoder, dynamic=False)
    if cache in ("planned", "compiled"):
        decoder.plan(pos, seg)
    decoder.step(prompts.ids, prompts.pos, prompts.seg)
    token = prompts.ids[:, -1:]

    def step() -> None:
        n = decoder.length
        decoder.step(token, pos[:, n:n + 1], seg[:, n:n + 1])

    if cache == "compiled":
        start = time.perf_counter()
        step()
        compile_s = time.perf_counter() - start
    total = cpu_ms(step, repeats)
    if cache != "planned":
        return total, {"compile (s, wall)": compile_s} if compile_s else {}
    n = decoder.length
    embeds = model.embed(token, pos[:, n:n + 1], decoder.k_ids[:, :n], decoder.k_pos[:, :n])
    linears = [m for m in model.backbone.get_decoder().modules() if isinstance(m, torch.nn.Linear)]
    x = {m.in_features: torch.randn(b, 1, m.in_features) for m in linears}
    hidden = torch.randn(b, model.backbone.config.hidden_size)
    parts = {
        "embedding": cpu_ms(lambda: model.embed(token, pos[:, n:n + 1], decoder.k_ids[:, :n], decoder.k_pos[:, :n]),
                            repeats),
        "mask rows": cpu_ms(lambda: decoder._mask(pos[:, n:n + 1], seg[:, n:n + 1],
                                                  torch.tensor([[n]]).expand(b, 1), n + 1), repeats),
        "linear layers alone": cpu_ms(lambda: [m(x[m.in_features]) for m in linears], repeats),
        "LM head + sampling": cpu_ms(lambda: greedy(policy)(model.logits(hidden)), repeats),
    }
    del embeds
    parts["backbone, other work (norms, rotary, attention, HF)"] = (
        total - parts["embedding"] - parts["mask rows"] - parts["linear layers alone"])
    return total, parts


def chunk_ms(policy: RynnPolicy, obs: dict, decoding: str, repeats: int) -> tuple[float, int]:
    prompts, template = policy.tokenize(obs)
    fn = dec.decode_actions_parallel if decoding == "parallel" else dec.decode_actions_sequential
    passes = fn(policy.model, prompts, template, greedy(policy))[1]
    return cpu_ms(lambda: fn(policy.model, prompts, template, greedy(policy)), repeats), passes


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--chunk", type=int, default=5, help="K")
    p.add_argument("--repeats", type=int, default=40)
    p.add_argument("--compile", action="store_true", help="also time the planned pass under torch.compile")
    args = add_benchmark_args(p).parse_args()
    spec = benchmark_spec(args, chunk_size=args.chunk)
    obs = fake_observation(spec, image_size=DEFAULT_IMAGE_SIZE, seed=0)
    with tempfile.TemporaryDirectory() as tmp, torch_threads(args.threads), torch.inference_mode():
        folder = build_tiny_checkpoint(Path(tmp) / "ckpt", spec)
        policy = RynnPolicy.from_pretrained(folder, mode="discrete", device=torch.device("cpu"))
        n_params = sum(w.numel() for w in policy.model.backbone.get_decoder().parameters())
        flops, bandwidth = machine_rates(args.repeats)
        caches = ("growing", "preallocated", "planned") + (("compiled",) if args.compile else ())
        passes = {c: one_token_pass(policy, obs, c, args.repeats) for c in caches}
        chunks = {d: chunk_ms(policy, obs, d, max(3, args.repeats // 8)) for d in ("sequential", "parallel")}
        prompt_len = int(policy.tokenize(obs)[0].lengths.max())
    print(f"threads {args.threads} | backbone {args.hidden} x {args.layers} ({n_params / 1e6:.1f}M parameters) | "
          f"prompt {prompt_len} tokens | K = {args.chunk}")
    print(f"machine: matmul {flops:.0f} GFLOP/s, memory {bandwidth:.1f} GB/s (this thread)")
    print(f"bounds of a one-token pass: FLOPs {2 * n_params / flops / 1e6:.3f} ms, "
          f"weight reads {n_params * 4 / bandwidth / 1e6:.3f} ms (fp32)")
    print("one-token pass, CPU ms:")
    for cache, (ms, _) in passes.items():
        print(f"  {cache:<14}{ms:8.2f}")
    print(f"  planned vs growing: {passes['growing'][0] / passes['planned'][0]:.2f}x faster")
    if args.compile:
        print(f"  compiled vs planned: {passes['planned'][0] / passes['compiled'][0]:.2f}x faster, after "
              f"{passes['compiled'][1]['compile (s, wall)']:.0f} s compiling its first call")
    print("the planned pass, CPU ms:")
    for part, ms in passes["planned"][1].items():
        print(f"  {part:<54}{ms:8.2f}")
    print("one chunk, CPU ms (passes):")
    for decoding, (ms, n) in chunks.items():
        print(f"  {decoding:<14}{ms:8.1f} ({n})")
    print(f"  parallel vs sequential: {chunks['sequential'][0] / chunks['parallel'][0]:.1f}x faster")


if __name__ == "__main__":
    main()
