"""Does reading the state as bin ids (one embedding per bin) need more samples than reading its value?
MLP policies on the object-state demos (8-D robot state + 5 objects' positions + task id -> K=5 action chunk),
inputs as (a) normalised values, (b) per-bin embeddings from one table shared by every dimension (how the
transformer reads state tokens), (c) (b) plus a learned projection of each bin's value. Equal samples (batch 16,
AdamW 1e-3), the same held-out episodes as training's split; prints the held-out L1 of the normalised chunk.

    python benchmarks/bins_probe.py [STEPS] [--dataset runs/ladder/data/spatial_objects]
                                    [--tokenizers runs/ladder/tokenizers_objects]
(the ladder's record_objects and tokenizers_objects stages make them; 8000 steps take about 6 minutes)"""
import argparse
import numpy as np, torch, torch.nn as nn
from rynn.data.lerobot_io import LeRobotSource
from rynn.data.dataset import split_episodes
from rynn.tokenizers import TokenizerSet
ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("steps", nargs="?", type=int, default=1100)
ap.add_argument("--dataset", default="runs/ladder/data/spatial_objects")
ap.add_argument("--tokenizers", default="runs/ladder/tokenizers_objects")
args = ap.parse_args()
torch.set_num_threads(1); torch.manual_seed(0)
src = LeRobotSource(args.dataset, views=("agentview",))
tok = TokenizerSet.load(args.tokenizers).state_action
S = tok.normalize("state", src.states); A = tok.normalize("action", src.actions)
bins = tok.encode("state", src.states)
tr, va = split_episodes(src.num_episodes, 0.1, 0)
K = 5
def rows(eps):
    X, Bn, T, Y = [], [], [], []
    for e in eps:
        a, b = src.episode_bounds[e]
        for t in range(a, b):
            idx = np.minimum(np.arange(t, t + K), b - 1)
            X.append(S[t]); Bn.append(bins[t]); T.append(src.task_index[t]); Y.append(A[idx])
    return [torch.tensor(np.array(v)) for v in (X, Bn, T, Y)]
Xtr, Btr, Ttr, Ytr = rows(tr); Xva, Bva, Tva, Yva = rows(va)
D, NB, NT = S.shape[1], tok.n_bins, int(src.task_index.max()) + 1
centers = torch.tensor(tok.normalized_from_bins(np.arange(NB)), dtype=torch.float32)
class Net(nn.Module):
    def __init__(self, mode, e=16):
        super().__init__(); self.mode = mode
        self.emb = nn.Embedding(NB, e); self.task = nn.Embedding(NT, 32)
        self.val = nn.Linear(1, e)
        inp = (D if mode == "value" else D * e) + 32
        self.mlp = nn.Sequential(nn.Linear(inp, 512), nn.GELU(), nn.Linear(512, 512), nn.GELU(), nn.Linear(512, 512), nn.GELU(), nn.Linear(512, K * A.shape[1]))
    def forward(self, x, b, t):
        if self.mode == "value": h = x
        else:
            h = self.emb(b)
            if self.mode == "bins+value": h = h + self.val(centers[b][..., None])
            h = h.flatten(1)
        return self.mlp(torch.cat([h, self.task(t)], 1)).view(-1, K, A.shape[1])
steps = args.steps
for mode in ("value", "bins", "bins+value"):
    torch.manual_seed(0); net = Net(mode); opt = torch.optim.AdamW(net.parameters(), 1e-3)
    g = torch.Generator().manual_seed(0)
    for s in range(steps):
        i = torch.randint(0, len(Xtr), (16,), generator=g)
        loss = (net(Xtr[i], Btr[i], Ttr[i]) - Ytr[i]).abs().mean(); opt.zero_grad(); loss.backward(); opt.step()
    with torch.no_grad():
        l1 = (net(Xva, Bva, Tva) - Yva).abs().mean().item(); l1x = (net(Xva, Bva, Tva) - Yva)[..., 0].abs().mean().item()
    print(f"{mode:11s} steps {steps} train-L1 {loss.item():.4f} held-out L1 {l1:.4f} (x {l1x:.4f})", flush=True)
