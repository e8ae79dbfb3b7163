"""GeoRefiner: a gated, bounded residual refiner of a base policy's nominal action chunk (seed Method, Eqs. 2-4),
plus the stage-1 depth and region heads, and its folder (config.json + model.safetensors).

    G = GeometryEncoder(views)                       R = RegionQFormer(G, F^l)
    T = ActionEncoder(A_nominal, F^a, F^s)           F = CrossBlocks(T queries, C = [G; R])
    gamma = sigmoid(MLP_gate(LN(F)))                 (2)  one per step and dimension
    dA = s * tanh(MLP_res(LN(H))), H = TemporalResidual(F)   (3)
    A_refined = A_nominal + gamma * dA               (4)

Why the bound holds: tanh lies in [-1, 1] and sigmoid in [0, 1], so |gamma * dA| <= s element-wise. The sum is
taken in the base's native units (the suite's action converter is the identity, rynn.refine.adapter), so no
round trip through the converters can move it past s.

RefinerEnsemble averages the corrections gamma_i * dA_i of several refiners (training seeds) that share one
interface and bound s: a mean of values each within [-s, s] lies in [-s, s], so the bound holds for it too.
`load_refiners` reads one folder or several, comma-separated.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import torch
from safetensors.torch import load_file, save_file
from torch import nn

from rynn.config import save_json
from rynn.refine.adapter import BenchmarkAdapter, mlp
from rynn.refine.config import RefinerConfig
from rynn.refine.encoder import ActionEncoder, CrossBlock, GeometryEncoder, RegionQFormer, TextEncoder

CONFIG_FILE = "config.json"
WEIGHTS_FILE = "model.safetensors"
ADAPTER_PREFIX = "adapter."  # the parameters stage 3 trains


@dataclass
class Context:
    """What the encoder gives the refiner and the stage-1 heads."""

    geometry: torch.Tensor  # G (B, V*P, D)
    regions: torch.Tensor  # R (B, Nq, D)


@dataclass
class Refinement:
    """A refined chunk with its gate and bounded residual, all (B, K, A) in native action units."""

    refined: torch.Tensor
    gate: torch.Tensor
    residual: torch.Tensor


class TemporalResidual(nn.Module):
    """H = F + Conv1d(GELU(Conv1d(LN(F)))) over time (kernel 3): the local dependencies between adjacent steps."""

    def __init__(self, d: int) -> None:
        super().__init__()
        self.norm = nn.LayerNorm(d)
        self.net = nn.Sequential(nn.Conv1d(d, d, 3, padding=1), nn.GELU(), nn.Conv1d(d, d, 3, padding=1))

    def forward(self, f: torch.Tensor) -> torch.Tensor:
        return f + self.net(self.norm(f).transpose(1, 2)).transpose(1, 2)  # (B, K, D)


class DepthHead(nn.Module):
    """Per-patch depth: each geometry token -> its patch*patch depths, tiled back to (B, V, S, S) (in depth_max)."""

    def __init__(self, config: RefinerConfig) -> None:
        super().__init__()
        self.config = config
        self.net = nn.Sequential(nn.LayerNorm(config.hidden), mlp(config.hidden, config.hidden, config.patch ** 2))

    def forward(self, geometry: torch.Tensor) -> torch.Tensor:
        c = self.config
        b, v, g, p = geometry.shape[0], len(c.views), c.grid, c.patch
        x = self.net(geometry).view(b, v, g, g, p, p)  # (B, V, gy, gx, py, px)
        return x.permute(0, 1, 2, 4, 3, 5).reshape(b, v, g * p, g * p)  # (B, V, S, S)


class RegionHead(nn.Module):
    """Region heatmap logits: region tokens R attend to G; the scaled dot products are per-patch logits
    (B, Nq, V, g, g)."""

    def __init__(self, config: RefinerConfig) -> None:
        super().__init__()
        self.config = config
        self.q, self.k = nn.Linear(config.hidden, config.hidden), nn.Linear(config.hidden, config.hidden)
        self.bias = nn.Parameter(torch.zeros(()))

    def forward(self, regions: torch.Tensor, geometry: torch.Tensor) -> torch.Tensor:
        c = self.config
        logits = self.q(regions) @ self.k(geometry).transpose(1, 2) / c.hidden ** 0.5 + self.bias  # (B, Nq, V*P)
        return logits.view(regions.shape[0], c.region_queries, len(c.views), c.grid, c.grid)


class Refiner(nn.Module):
    """GeoRefiner at tiny scale; `refine` is the inference entry, `encode` + the heads serve stage 1."""

    def __init__(self, config: RefinerConfig) -> None:
        super().__init__()
        self.config = config
        d, a = config.hidden, config.action_dim
        self.adapter = BenchmarkAdapter(config)
        self.text = TextEncoder(config)
        self.geometry = GeometryEncoder(config)
        self.region_qformer = RegionQFormer(config)
        self.action_encoder = ActionEncoder(config)
        self.blocks = nn.ModuleList(CrossBlock(config) for _ in range(config.refiner_layers))
        self.gate_head = nn.Sequential(nn.LayerNorm(d), mlp(d, d, a))
        self.temporal = TemporalResidual(d)
        self.residual_head = nn.Sequential(nn.LayerNorm(d), mlp(d, d, a))
        self.depth_head = DepthHead(config)
        self.region_head = RegionHead(config)
        self.register_buffer("bound", torch.tensor(config.bound, dtype=torch.float32), persistent=False)
        last = self.gate_head[1][-1]
        nn.init.zeros_(last.weight)  # gamma = sigmoid(gate_init_bias) exactly at init, whatever the input
        nn.init.constant_(last.bias, config.gate_init_bias)
        # The residual starts at exactly 0 (its last layer zeroed), so an untrained refiner is the identity whatever
        # the gate; a gate closed at init instead (bias -8) never opened: both factors of gamma * dA got gradients
        # scaled by the other's ~3e-4, and stage 2 left the nominal chunk as it was after 600 steps.
        res = self.residual_head[1][-1]
        nn.init.zeros_(res.weight)
        nn.init.zeros_(res.bias)

    def encode(self, images: torch.Tensor, text_ids: torch.Tensor) -> Context:
        """Adapted views (B, V, 3, S, S) and byte ids (B, L) -> G and R."""
        geometry = self.geometry(images)
        text, pad = self.text(text_ids)
        return Context(geometry, self.region_qformer(geometry, text, pad))

    def refine_with(self, context: Context, nominal: torch.Tensor, state: torch.Tensor,
                    window_states: torch.Tensor | None = None) -> Refinement:
        """Refine native nominal chunks (B, K, A) given the encoded context and native states (B, S); with
        `state_window`, `window_states` (B, K, S) are the states each nominal action was taken at (a refiner
        without it ignores them)."""
        c = self.config
        if nominal.ndim != 3 or nominal.shape[-1] != c.action_dim or not 1 <= nominal.shape[1] <= c.chunk_size:
            raise ValueError(f"expected nominal chunks (B, K<={c.chunk_size}, {c.action_dim}), "
                             f"got shape {tuple(nominal.shape)}")
        f_a, f_s = self.adapter(nominal, state)
        delta = None
        if c.state_window:
            if window_states is None or window_states.shape[:2] != nominal.shape[:2]:
                got = None if window_states is None else tuple(window_states.shape)
                raise ValueError(f"this refiner reads the window's states (state_window): expected window_states "
                                 f"({nominal.shape[0]}, {nominal.shape[1]}, {c.state_dim}), got {got}")
            delta = self.adapter.window_delta(window_states, state)
        tokens = self.action_encoder(self.adapter.canonical_action(nominal), f_a, f_s, delta)  # T (B, K, D)
        ctx = torch.cat([context.geometry, context.regions], 1) if c.use_regions else context.geometry  # C
        for block in self.blocks:
            tokens = block(tokens, ctx)  # F (B, K, D)
        if c.use_gate:
            gate = torch.sigmoid(self.gate_head(tokens))  # (2)
        else:
            gate = torch.ones_like(nominal)
        residual = self.bound * torch.tanh(self.residual_head(self.temporal(tokens)))  # (3)
        return Refinement(nominal + gate * residual, gate, residual)  # (4)

    def forward(self, images: torch.Tensor, text_ids: torch.Tensor, nominal: torch.Tensor,
                state: torch.Tensor, window_states: torch.Tensor | None = None) -> Refinement:
        return self.refine_with(self.encode(images, text_ids), nominal, state, window_states)

    def adapter_parameters(self) -> list[nn.Parameter]:
        """The benchmark adapter's MLP calibrations: the only parameters stage 3 trains."""
        return list(self.adapter.parameters())

    def save_pretrained(self, folder: str | Path) -> Path:
        """Write config.json and model.safetensors to `folder`."""
        return save_refiner(self, folder)


# The config fields every member of an ensemble must share: what the view adapter, the text encoding and the
# policy wrapper read from `ensemble.config`, and the bound s the average keeps.
INTERFACE_FIELDS = ("benchmark", "chunk_size", "chunk_anchor", "action_dim", "state_dim", "views", "image_size",
                    "text_len", "bound", "state_window")


class RefinerEnsemble(nn.Module):
    """Refiners of one interface (INTERFACE_FIELDS) whose corrections are averaged: refined = nominal +
    mean_i(gamma_i * dA_i). The returned gate is 1 and the residual is that mean, so Eq. (4) reads the same."""

    def __init__(self, members: list[Refiner]) -> None:
        super().__init__()
        if len(members) < 2:
            raise ValueError(f"an ensemble needs at least 2 refiners, got {len(members)}")
        first = members[0].config
        for i, member in enumerate(members[1:], 1):
            differ = [f for f in INTERFACE_FIELDS if getattr(member.config, f) != getattr(first, f)]
            if differ:
                raise ValueError(f"refiner {i} of the ensemble differs from refiner 0 in {differ}: "
                                 + ", ".join(f"{f} {getattr(member.config, f)!r} != {getattr(first, f)!r}"
                                             for f in differ))
        self.members = nn.ModuleList(members)
        self.config = first

    def forward(self, images: torch.Tensor, text_ids: torch.Tensor, nominal: torch.Tensor,
                state: torch.Tensor, window_states: torch.Tensor | None = None) -> Refinement:
        delta = torch.stack([m(images, text_ids, nominal, state, window_states).refined - nominal
                             for m in self.members]).mean(0)
        return Refinement(nominal + delta, torch.ones_like(nominal), delta)


def refiner_folders(spec: str | Path) -> list[Path]:
    """The folders of a `--refiner` value: one folder, or several comma-separated (an ensemble)."""
    parts = [p.strip() for p in str(spec).split(",")]
    if not all(parts):
        raise ValueError(f"expected a refiner folder or comma-separated folders, got {str(spec)!r}")
    return [Path(p) for p in parts]


def load_refiners(spec: str | Path, map_location: str | torch.device = "cpu") -> Refiner | RefinerEnsemble:
    """The refiner of one folder, or the RefinerEnsemble of several comma-separated ones."""
    folders = refiner_folders(spec)
    if len(folders) == 1:
        return load_refiner(folders[0], map_location)
    return RefinerEnsemble([load_refiner(f, map_location) for f in folders]).eval()


def save_refiner(model: Refiner, folder: str | Path, state_dict: dict | None = None) -> Path:
    """A refiner folder: config.json + model.safetensors; `state_dict` overrides the model's (e.g. unwrapped)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    save_json(model.config, folder / CONFIG_FILE)
    state = state_dict if state_dict is not None else model.state_dict()
    save_file({k: v.detach().cpu().contiguous().clone() for k, v in state.items()}, str(folder / WEIGHTS_FILE),
              metadata={"format": "pt"})
    return folder


def is_refiner_folder(folder: str | Path) -> bool:
    """Whether `folder` holds config.json and model.safetensors."""
    folder = Path(folder)
    return (folder / CONFIG_FILE).is_file() and (folder / WEIGHTS_FILE).is_file()


def load_refiner(folder: str | Path, map_location: str | torch.device = "cpu") -> Refiner:
    """Rebuild a Refiner from its folder, in eval mode; a folder whose tensors do not match its config is an error
    naming them."""
    folder = Path(folder)
    if not is_refiner_folder(folder):
        raise FileNotFoundError(f"{folder} is not a refiner folder (needs {CONFIG_FILE} and {WEIGHTS_FILE})")
    from rynn.config import ConfigError

    try:
        config = RefinerConfig.from_json(folder / CONFIG_FILE)
    except (ConfigError, ValueError) as exc:
        raise ValueError(f"{folder / CONFIG_FILE}: not a refiner config ({exc})") from None
    model = Refiner(config)
    state = load_file(str(folder / WEIGHTS_FILE), device=str(map_location))
    expected = model.state_dict()
    missing, unexpected = sorted(set(expected) - set(state)), sorted(set(state) - set(expected))
    wrong = [k for k in expected if k in state and expected[k].shape != state[k].shape]
    if missing or unexpected or wrong:
        raise ValueError(f"{folder / WEIGHTS_FILE} does not hold the refiner {CONFIG_FILE} describes: missing "
                         f"{missing[:5]}, unexpected {unexpected[:5]}, wrong shapes {wrong[:5]}")
    model.load_state_dict(state)
    return model.to(map_location).eval()
