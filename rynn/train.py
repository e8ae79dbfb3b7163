"""`python -m rynn.train RECIPE [key=value ...]`: the training entry point that `accelerate launch -m rynn.train`
runs (the rynn-train command). The training code lives in rynn.training: `recipe` (the dataclasses and their YAML
loader), `data` (datasets, split and batch order), `checkpoints` (the training state) and `loop` (setup, the step,
the loop).

    accelerate launch --config_file recipes/accelerate/cpu.yaml -m rynn.train recipes/tiny-cpu.yaml train.steps=200
"""

import sys

if __name__ == "__main__":
    from rynn.cli.train import main

    sys.exit(main())
