"""What a trained GeoRefiner's gate and residual do on its own stage-2 chunks.

    python benchmarks/refiner_gate.py REFINER_FOLDER DATA_NPZ [REFINER_FOLDER DATA_NPZ ...] [--batches 8]

DATA_NPZ is a recording of rynn.refine.train (`data-*.npz` under a stage's `out` or `data_dir`). On batches of
64 synthetic nominal chunks (the stage-2 error family, rynn.refine.errors, seeded), it prints the mean gate
gamma, the mean |dA| / s of the residual (1: at its bound everywhere), and the mean |A_refined - A_nominal|:
whether the correction's size is carried by the gate or by the residual. It also prints stage 2's action loss
(smooth-L1 to the expert's chunk, rynn.refine.losses.action_loss) of the nominal and of the refined chunks: how
well the refiner fits the chunks it trained on (a refiner with the state window reads the window's states).
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from rynn.refine.data import RefinerData
from rynn.refine.errors import ActionErrorConfig
from rynn.refine.losses import action_loss
from rynn.refine.model import load_refiner
from rynn.refine.train import to_inputs


def gate_stats(folder: str, data_path: str, batches: int, seed: int = 0) -> dict[str, float]:
    """Means over `batches` batches of 64: gate, |residual| / bound, |refined - nominal|, and the action loss of
    the nominal and of the refined chunks."""
    model = load_refiner(folder).eval()
    bound = torch.tensor(model.config.bound)
    data = RefinerData(data_path, model.config)
    rng = np.random.default_rng(seed)
    gate, residual, moved, loss_nominal, loss_refined = [], [], [], [], []
    with torch.no_grad():
        for _ in range(batches):
            b = data.chunk_batch(rng, 64, ActionErrorConfig())
            images, text, state = to_inputs(b, model.config, torch.device("cpu"))
            nominal, expert = torch.as_tensor(b["nominal"]), torch.as_tensor(b["expert"])
            window = b.get("window_states")
            out = model(images, text, nominal, state, None if window is None else torch.as_tensor(window))
            gate.append(out.gate.mean().item())
            residual.append((out.residual.abs() / bound).mean().item())
            moved.append((out.refined - nominal).abs().mean().item())
            loss_nominal.append(action_loss(nominal, expert, model.config).item())
            loss_refined.append(action_loss(out.refined, expert, model.config).item())
    return {"gate": float(np.mean(gate)), "residual": float(np.mean(residual)), "moved": float(np.mean(moved)),
            "loss_nominal": float(np.mean(loss_nominal)), "loss_refined": float(np.mean(loss_refined))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("pairs", nargs="+", help="REFINER_FOLDER DATA_NPZ, repeated")
    parser.add_argument("--batches", type=int, default=8)
    args = parser.parse_args()
    if len(args.pairs) % 2:
        parser.error(f"expected REFINER_FOLDER DATA_NPZ pairs, got {len(args.pairs)} paths")
    torch.set_num_threads(1)
    print("| refiner | mean gamma | mean abs dA / s | mean abs(refined - nominal) | action loss: nominal -> refined |")
    print("| --- | ---: | ---: | ---: | --- |")
    for folder, data_path in zip(args.pairs[::2], args.pairs[1::2]):
        s = gate_stats(folder, data_path, args.batches)
        print(f"| {folder} | {s['gate']:.3f} | {s['residual']:.3f} | {s['moved']:.4f} | "
              f"{s['loss_nominal']:.4f} -> {s['loss_refined']:.4f} |")


if __name__ == "__main__":
    main()
