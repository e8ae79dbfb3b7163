"""Training a RynnModel from a recipe: `recipe` (the dataclasses of a run and their YAML loader), `data` (the
datasets of a recipe, the episode split and the batch order), `checkpoints` (the training state written beside a
model folder, resumable without unpickling) and `loop` (setup, the optimizer step, the loop). The command is
`python -m rynn.train` (rynn/train.py) or rynn-train.
"""
