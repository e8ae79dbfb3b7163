"""Test-wide settings: offline hubs, EGL rendering, one BLAS/torch thread.

Tiny models on a 2-core machine run several times faster on one thread than on oversubscribed ones (measured:
one model test folder took 217 s with default threads beside other work and 36 s with one), and spawned
workers inherit the environment.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ["HF_HUB_OFFLINE"] = "1"
os.environ.setdefault("TOKENIZERS_PARALLELISM", "false")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import torch  # noqa: E402  (after the environment above, so it reads OMP_NUM_THREADS)

torch.set_num_threads(int(os.environ["OMP_NUM_THREADS"]))
