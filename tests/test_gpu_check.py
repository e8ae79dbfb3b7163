"""benchmarks/gpu_check.py: skips cleanly without a GPU, and its code runs end to end on the CPU (--dry-run)."""

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import torch

SCRIPT = Path(__file__).parents[1] / "benchmarks" / "gpu_check.py"


def load():
    spec = importlib.util.spec_from_file_location("gpu_check", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.skipif(torch.cuda.is_available(), reason="a GPU is present: the check runs instead of skipping")
def test_without_a_gpu_it_says_so_and_exits_0(capsys):
    assert load().main([]) == 0
    assert "no CUDA device, skipped" in capsys.readouterr().out


def test_the_datasheet_peak_is_known_for_the_lent_gpus_only_on_cuda():
    check = load()
    assert check.datasheet_peak(torch.device("cpu")) is None
    assert {"H100", "H200"} <= set(check.BF16_PEAK_TFLOPS)


@pytest.mark.slow
def test_the_dry_run_trains_and_runs_fsdp_forward_backward_on_cpu():
    env = {**os.environ, "OMP_NUM_THREADS": "1", "CUDA_VISIBLE_DEVICES": ""}
    out = subprocess.run([sys.executable, str(SCRIPT), "--dry-run"], capture_output=True, text=True, env=env,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    train = re.search(r"^1\. .* ([\d,]+) tokens/s, .* loss ([\d.]+)$", out.stdout, re.M)
    fsdp = re.search(r"^4\. chameleon-7b sizes under FSDP2 on 1 device\(s\): .* in ([\d.]+) s, .* loss ([\d.]+)$",
                     out.stdout, re.M)
    assert train and fsdp, out.stdout
    assert float(train.group(1).replace(",", "")) > 0 and 0 < float(train.group(2)) < 100
    assert 0 < float(fsdp.group(2)) < 100
