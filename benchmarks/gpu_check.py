"""The GPU check, ready for the day a GPU is lent (`make gpu-check`; about 3-6 minutes on one H100, at most 10).

    python benchmarks/gpu_check.py                       # every part that the visible GPUs allow
    python benchmarks/gpu_check.py --steps 300 --skip-7b
    python benchmarks/gpu_check.py --dry-run             # the same code on the CPU at tiny sizes (the test runs it)

Without a CUDA device it prints that it skipped and exits 0 (CI, `make bench`). With one it reports, in order:
1. `recipes/base-gpu.yaml`'s model (about 220M parameters) trained for --steps steps in bf16 on synthetic batches
   in the recipe's layout (benchmarks/train_speed.py's, 32 x --seq-len tokens): tokens/s, model FLOP/s, MFU
   against the GPU's dense bf16 peak (its datasheet figure when the GPU is known, else the measured matmul peak)
   and against the measured matmul peak, and the peak memory;
2. the FlexAttention path (`backbone.attn_implementation: flex_attention`, the action-attention rule as a mask_mod,
   no T x T mask): its hidden states against sdpa's under the float mask, and its training tokens/s;
3. with two or more GPUs, the same training as 1 under DDP on 2 GPUs (an `accelerate launch` of this script);
4. the chameleon-7b recipe's model (a Chameleon of 7B parameters at random init: no weights offline) wrapped by
   FSDP2 `fully_shard` over the visible GPUs, one forward and backward on one batch in bf16 with activation
   checkpointing, when free memory allows: each GPU first builds the whole fp32 model (28 GB), so one GPU needs
   about 8 bytes a parameter (weights and gradients) plus activations, 64 GB.
Copy the printed figures into docs/TRAINING.md ("GPU check").
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

import torch

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.train_speed import DEFAULT_VOCAB, matmul_peak, step_flops, synthetic_batch  # noqa: E402
from rynn.model.config import RynnConfig  # noqa: E402
from rynn.model.rynn_model import RynnModel  # noqa: E402
from rynn.training.recipe import load_recipe  # noqa: E402

# Dense bf16 tensor-core peaks from the datasheets (no sparsity), by a substring of torch's device name.
BF16_PEAK_TFLOPS = {"H200": 989.0, "H100 SXM": 989.0, "H100 NVL": 835.0, "H100 PCIe": 756.0, "H100": 989.0,
                    "A100": 312.0, "L40S": 362.0, "A10G": 70.0}
# Chameleon-7B's sizes (its config.json): the recipe loads them from a local folder, which this machine lacks.
CHAMELEON_7B = {"hidden_size": 4096, "num_layers": 32, "num_heads": 32, "intermediate_size": 11008,
                "max_position_embeddings": 4096}


def datasheet_peak(device: torch.device) -> float | None:
    """The GPU's dense bf16 peak in FLOP/s, or None when its name is not in the table."""
    if device.type != "cuda":
        return None
    name = torch.cuda.get_device_name(device)
    return next((tf * 1e12 for key, tf in BF16_PEAK_TFLOPS.items() if key in name), None)


def sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def peak_memory_gib(device: torch.device) -> float:
    return torch.cuda.max_memory_allocated(device) / 2 ** 30 if device.type == "cuda" else float("nan")


def model_config(recipe_path: Path, overrides: list[str], vocab: int) -> tuple[RynnConfig, int]:
    """The recipe's model (at the tokenizers' vocabulary size) and its per-device batch size."""
    recipe = load_recipe(recipe_path, overrides)
    config = recipe.model.with_vocab(vocab)
    if config.image_embed.enabled:
        from benchmarks.train_speed import TINY_IMAGE_LAYOUT

        config = config.with_image_layout(**TINY_IMAGE_LAYOUT)
    return config, recipe.train.batch_size


def train_steps(config: RynnConfig, batch_size: int, seq_len: int, steps: int, device: torch.device,
                dtype: torch.dtype | None, vocab: int) -> dict[str, float]:
    """`steps` AdamW steps on one synthetic batch (after 3 warm-up steps): tokens/s, model FLOP/s, memory."""
    torch.manual_seed(0)
    with torch.device(device):
        model = RynnModel(config)
    opt = torch.optim.AdamW(model.parameters(), lr=1e-4, fused=device.type == "cuda")
    batch = synthetic_batch(vocab, batch_size, seq_len, config.chunk_size, config.action_dim,
                            torch.Generator().manual_seed(0))
    batch = {k: v.to(device) for k, v in batch.items()}
    flops = step_flops(model, batch)
    if device.type == "cuda":
        torch.cuda.reset_peak_memory_stats(device)
    autocast = torch.autocast(device.type, dtype=dtype, enabled=dtype is not None)
    start = 0.0
    for i in range(steps + 3):
        if i == 3:
            sync(device)
            start = time.perf_counter()
        with autocast:
            loss, _ = model(batch)
        loss.backward()
        opt.step()
        opt.zero_grad(set_to_none=True)
    sync(device)
    step_s = (time.perf_counter() - start) / max(1, steps)
    return {"params": sum(p.numel() for p in model.parameters()), "step_s": step_s,
            "tokens_s": batch["input_ids"].numel() / step_s, "flops_s": flops / step_s,
            "memory_gib": peak_memory_gib(device), "loss": loss.item()}


def flex_against_sdpa(config: RynnConfig, device: torch.device, vocab: int, seq_len: int) -> float:
    """Largest |difference| of the hidden states of the flex_attention and sdpa backbones (same weights)."""
    import copy

    torch.manual_seed(0)
    with torch.device(device):
        sdpa = RynnModel(config).eval()
        flex_config = copy.deepcopy(config)
        flex_config.backbone.attn_implementation = "flex_attention"
        flex = RynnModel(flex_config, hf_config=sdpa.backbone.config).eval()
    flex.load_state_dict(sdpa.state_dict())
    batch = synthetic_batch(vocab, 4, seq_len, config.chunk_size, config.action_dim, torch.Generator().manual_seed(1))
    ids, seg = batch["input_ids"].to(device), batch["segment_ids"].to(device)
    with torch.no_grad():
        return float((flex.hidden_states(ids, seg) - sdpa.hidden_states(ids, seg)).abs().max())


def fsdp_forward_backward(config: RynnConfig, seq_len: int, device: torch.device) -> dict[str, float]:
    """One forward + backward of `config`'s model under FSDP2 over this process group, in bf16."""
    import torch.distributed as dist
    from torch.distributed.fsdp import MixedPrecisionPolicy, fully_shard

    torch.manual_seed(0)
    with torch.device(device):  # random init on the device (no weights offline), then sharded in place
        model = RynnModel(config)
    model.backbone.gradient_checkpointing_enable()
    mp = MixedPrecisionPolicy(param_dtype=torch.bfloat16 if device.type == "cuda" else torch.float32,
                              reduce_dtype=torch.float32)
    for block in model.backbone.get_decoder().layers:
        fully_shard(block, mp_policy=mp)
    fully_shard(model, mp_policy=mp)
    batch = synthetic_batch(config.vocab_size, 1, seq_len, config.chunk_size, config.action_dim,
                            torch.Generator().manual_seed(0))
    batch = {k: v.to(device) for k, v in batch.items()}
    if device.type == "cuda":
        torch.cuda.reset_peak_memory_stats(device)
    sync(device)
    start = time.perf_counter()
    loss, _ = model(batch)
    loss.backward()
    sync(device)
    return {"params": sum(p.numel() for p in model.parameters()) * dist.get_world_size(),
            "seconds": time.perf_counter() - start, "memory_gib": peak_memory_gib(device), "loss": loss.item()}


def print_training(title: str, r: dict[str, float], device: torch.device, measured_peak: float) -> None:
    sheet = datasheet_peak(device)
    mfu = f"{100 * r['flops_s'] / sheet:.1f}% of the datasheet bf16 peak, " if sheet else ""
    print(f"{title}: {r['params'] / 1e6:.0f}M parameters, {r['step_s'] * 1e3:.1f} ms a step, "
          f"{r['tokens_s']:,.0f} tokens/s, {r['flops_s'] / 1e12:.1f} TFLOP/s ({mfu}"
          f"{100 * r['flops_s'] / measured_peak:.1f}% of the measured matmul peak), "
          f"peak memory {r['memory_gib']:.2f} GiB, loss {r['loss']:.3f}")


def ddp_worker(args: argparse.Namespace) -> None:
    """One process of the 2-GPU DDP launch: the training of part 1 under accelerate's DDP."""
    from accelerate import Accelerator

    acc = Accelerator(mixed_precision="bf16")
    config, batch_size = model_config(args.recipe, args.overrides, args.vocab)
    torch.manual_seed(0)
    model = RynnModel(config)
    opt = torch.optim.AdamW(model.parameters(), lr=1e-4)
    model, opt = acc.prepare(model, opt)
    batch = synthetic_batch(args.vocab, batch_size, args.seq_len, config.chunk_size, config.action_dim,
                            torch.Generator().manual_seed(acc.process_index))
    batch = {k: v.to(acc.device) for k, v in batch.items()}
    start = 0.0
    for i in range(args.steps + 3):
        if i == 3:
            sync(acc.device)
            start = time.perf_counter()
        loss, _ = model(batch)
        acc.backward(loss)
        opt.step()
        opt.zero_grad(set_to_none=True)
    sync(acc.device)
    step_s = (time.perf_counter() - start) / max(1, args.steps)
    tokens = batch["input_ids"].numel() * acc.num_processes
    if acc.is_main_process:
        print(f"3. DDP on {acc.num_processes} GPUs: {step_s * 1e3:.1f} ms a step, {tokens / step_s:,.0f} tokens/s "
              f"over all GPUs, peak memory {peak_memory_gib(acc.device):.2f} GiB a GPU")


def fsdp_worker(args: argparse.Namespace, device: torch.device) -> None:
    """Part 4 in this process (one rank of the process group; a group of one without a launcher)."""
    import torch.distributed as dist

    if not dist.is_initialized():
        backend = "nccl" if device.type == "cuda" else "gloo"
        if "RANK" in os.environ:
            dist.init_process_group(backend)
        else:
            dist.init_process_group(backend, store=dist.HashStore(), rank=0, world_size=1)
    if device.type == "cuda":
        device = torch.device("cuda", int(os.environ.get("LOCAL_RANK", 0)))
        torch.cuda.set_device(device)
    sizes = CHAMELEON_7B if not args.dry_run else {"hidden_size": 64, "num_layers": 2, "num_heads": 4,
                                                   "intermediate_size": 128, "max_position_embeddings": 512}
    overrides = ["model.backbone.kind=chameleon", "model.backbone.pretrained_path=null",
                 *(f"model.backbone.{k}={v}" for k, v in sizes.items())]
    config, _ = model_config(ROOT / "recipes" / "chameleon-7b.yaml", overrides, args.vocab)
    r = fsdp_forward_backward(config, args.seq_len, device)
    if dist.get_rank() == 0:
        print(f"4. chameleon-7b sizes under FSDP2 on {dist.get_world_size()} device(s): {r['params'] / 1e9:.2f}B "
              f"parameters, one forward + backward of 1 x {args.seq_len} tokens in {r['seconds']:.2f} s, "
              f"peak memory {r['memory_gib']:.1f} GiB a device, loss {r['loss']:.3f}")
    dist.destroy_process_group()


def launch_self(n: int, flag: str, args: argparse.Namespace) -> int:
    """Run this script's `flag` part as an accelerate launch of n processes; its return code."""
    argv = [sys.executable, "-m", "accelerate.commands.launch", "--num_processes", str(n),
            "--config_file", str(ROOT / "recipes" / "accelerate" / "multi_gpu.yaml"), __file__, flag,
            "--steps", str(args.steps), "--seq-len", str(args.seq_len), *args.overrides]
    return subprocess.run(argv, cwd=ROOT, timeout=300).returncode


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--recipe", type=Path, default=ROOT / "recipes" / "base-gpu.yaml")
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--seq-len", type=int, default=1024)
    p.add_argument("--vocab", type=int, default=DEFAULT_VOCAB)
    p.add_argument("--skip-7b", action="store_true", help="leave out part 4")
    p.add_argument("--dry-run", action="store_true", help="the CPU at tiny sizes, fp32: checks the code, not a GPU")
    p.add_argument("--ddp-worker", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--fsdp-worker", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("overrides", nargs="*", help="recipe overrides for parts 1-3, e.g. train.batch_size=16")
    args = p.parse_args(argv)
    if args.dry_run:
        args.recipe, args.steps, args.seq_len = ROOT / "recipes" / "tiny-cpu.yaml", min(args.steps, 2), 128
        args.overrides = [*args.overrides, "train.batch_size=2", "model.backbone.hidden_size=64",
                          "model.backbone.num_layers=2", "model.backbone.intermediate_size=128"]
    if args.ddp_worker:
        ddp_worker(args)
        return 0
    if not torch.cuda.is_available() and not args.dry_run:
        print("gpu-check: no CUDA device, skipped (run it where a GPU is lent; --dry-run checks the code on CPU)")
        return 0
    device = torch.device("cpu" if args.dry_run else "cuda")
    if args.fsdp_worker:
        fsdp_worker(args, device)
        return 0
    dtype = None if args.dry_run else torch.bfloat16
    name = "cpu (dry run)" if args.dry_run else torch.cuda.get_device_name(device)
    n_gpus = 0 if args.dry_run else torch.cuda.device_count()
    print(f"gpu-check on {name}, {n_gpus} GPU(s), torch {torch.__version__}")
    measured = matmul_peak(device, dtype or torch.float32, n=512 if args.dry_run else 8192, reps=4)
    sheet = datasheet_peak(device)
    print(f"matmul peak measured {measured / 1e12:.1f} TFLOP/s"
          + (f", datasheet dense bf16 {sheet / 1e12:.0f} TFLOP/s" if sheet else ""))
    config, batch_size = model_config(args.recipe, args.overrides, args.vocab)
    print_training(f"1. {args.recipe.name}, batch {batch_size} x {args.seq_len}",
                   train_steps(config, batch_size, args.seq_len, args.steps, device, dtype, args.vocab),
                   device, measured)
    if args.dry_run:
        print("2. flex_attention: skipped in the dry run (CUDA only)")
    else:
        diff = flex_against_sdpa(config, device, args.vocab, args.seq_len)
        import copy

        flex_config = copy.deepcopy(config)
        flex_config.backbone.attn_implementation = "flex_attention"
        print(f"2. flex_attention: hidden states against sdpa's, max |difference| {diff:.2e}")
        print_training("   trained with flex_attention",
                       train_steps(flex_config, batch_size, args.seq_len, max(20, args.steps // 4), device, dtype,
                                   args.vocab), device, measured)
    if n_gpus >= 2:
        rc = launch_self(2, "--ddp-worker", args)
        print(f"   (DDP launch exit {rc})")
    else:
        print("3. DDP: skipped (one GPU)" if not args.dry_run else "3. DDP: skipped in the dry run")
    if args.skip_7b:
        print("4. chameleon-7b: skipped (--skip-7b)")
        return 0
    if not args.dry_run:
        free = sum(torch.cuda.mem_get_info(i)[0] for i in range(n_gpus))
        need = 8 * 7.0e9 + 8 * 2 ** 30 * n_gpus  # fp32 weights + grads, and activations a GPU
        if min(torch.cuda.mem_get_info(i)[0] for i in range(n_gpus)) < 4 * 7.0e9 + 8 * 2 ** 30 or free < need:
            print(f"4. chameleon-7b: skipped, {free / 2 ** 30:.0f} GiB free over the GPUs, about "
                  f"{need / 2 ** 30:.0f} needed")
            return 0
        if n_gpus >= 2:
            argv4 = [sys.executable, "-m", "torch.distributed.run", "--nproc_per_node", str(n_gpus), __file__,
                     "--fsdp-worker", "--seq-len", str(args.seq_len)]
            return subprocess.run(argv4, cwd=ROOT, timeout=400).returncode
    fsdp_worker(args, device)
    return 0


if __name__ == "__main__":
    sys.exit(main())
