"""`rynn-train RECIPE.yaml [key.path=value ...]`: train a recipe in this process.

For several processes (DDP, FSDP) launch the same entry point through accelerate:
`accelerate launch --config_file recipes/accelerate/multi_gpu.yaml --num_processes N -m rynn.train RECIPE.yaml`.
"""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    from rynn.train import main as train_main

    return train_main(sys.argv[1:] if argv is None else argv)


if __name__ == "__main__":
    sys.exit(main())
