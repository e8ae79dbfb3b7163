"""State and action tokenizer: per-dimension normalisation to [-1, 1] from dataset statistics, then uniform bins.

Statistics (min/max or q01/q99, a config choice) are computed from the training data and saved with the
tokenizer. Dimensions listed in `keep_dims` (the gripper action) are already in [-1, 1] and kept as is.

Demo ranges are narrower than what a policy meets: the fingers never close on nothing in a successful demo, and
a corrected tilt spans a few hundredths of a radian. `margin` widens each fitted range by that fraction of its
span on both sides and `min_span` gives every range at least that width (raw units), so that states outside the
demos (a missed grasp) and corrections land in bins of their own instead of the edge bin.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rynn.config import from_dict, to_dict
from rynn.constants import GRIPPER

BIN_KINDS = ("state", "action")
CONFIG_FILE = "config.json"
STATS_FILE = "stats.json"
_EPS = 1e-8


@dataclass
class StateActionConfig:
    """How states and actions are normalised and binned."""

    n_bins: int = 256
    stats: str = "minmax"  # "minmax" or "quantile" (q01/q99)
    quantiles: tuple[float, float] = (0.01, 0.99)
    margin: float = 0.0  # widen each fitted [low, high] by margin * span on both sides
    min_span: float = 0.0  # ... and to at least this width (raw units), centred on the fitted range
    state_keep_dims: tuple[int, ...] = ()
    action_keep_dims: tuple[int, ...] = (GRIPPER,)  # the gripper: already -1 open, +1 closed

    def __post_init__(self) -> None:
        if not 2 <= self.n_bins <= 65536:
            raise ValueError(f"n_bins must be in [2, 65536], got {self.n_bins}")
        if self.stats not in ("minmax", "quantile"):
            raise ValueError(f"stats must be 'minmax' or 'quantile', got {self.stats!r}")
        lo, hi = self.quantiles
        if not 0.0 <= lo < hi <= 1.0:
            raise ValueError(f"quantiles must satisfy 0 <= lo < hi <= 1, got {self.quantiles}")
        if not (self.margin >= 0 and self.min_span >= 0):
            raise ValueError(f"margin and min_span must be >= 0, got {self.margin}, {self.min_span}")

    def keep_dims(self, kind: str) -> tuple[int, ...]:
        return self.state_keep_dims if kind == "state" else self.action_keep_dims


@dataclass
class Stats:
    """Per-dimension range [low, high] that maps to [-1, 1]."""

    low: np.ndarray
    high: np.ndarray
    keep: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))  # (D,) bool: dimension kept as is

    @property
    def dim(self) -> int:
        return int(self.low.shape[0])


class StateActionTokenizer:
    """Normalises and bins states and actions; `encode(kind, x)` gives local bin ids in [0, n_bins)."""

    def __init__(self, config: StateActionConfig, stats: dict[str, Stats]):
        self.config = config
        self.stats = stats
        self.clip_counts = {k: 0 for k in BIN_KINDS}
        for kind in BIN_KINDS:
            if kind not in stats:
                raise ValueError(f"missing statistics for {kind!r}; have {sorted(stats)}")

    # ---- construction -------------------------------------------------------------------------------------
    @classmethod
    def fit(cls, states: np.ndarray, actions: np.ndarray, config: StateActionConfig | None = None):
        """Compute statistics from (N, D_state) states and (N, D_action) actions of the training data."""
        config = config or StateActionConfig()
        stats = {}
        for kind, x in (("state", states), ("action", actions)):
            x = np.asarray(x, np.float64)
            if x.ndim != 2 or x.shape[0] == 0:
                raise ValueError(f"expected {kind}s of shape (N, D) with N > 0, got {x.shape}")
            if config.stats == "minmax":
                low, high = x.min(0), x.max(0)
            else:
                low, high = np.quantile(x, config.quantiles, axis=0)
            low, high = _widen(low, high, config.margin, config.min_span)  # both kinds of statistics
            keep = np.zeros(x.shape[1], bool)
            for d in config.keep_dims(kind):
                if not 0 <= d < x.shape[1]:
                    raise ValueError(f"{kind}_keep_dims entry {d} out of range for {kind} dim {x.shape[1]}")
                keep[d] = True
            low, high = np.where(keep, -1.0, low), np.where(keep, 1.0, high)
            stats[kind] = Stats(low=low, high=high, keep=keep)
        return cls(config, stats)

    # ---- properties ---------------------------------------------------------------------------------------
    @property
    def n_bins(self) -> int:
        return self.config.n_bins

    @property
    def bin_width(self) -> float:
        """Width of one bin in normalised units."""
        return 2.0 / self.n_bins

    def dim(self, kind: str) -> int:
        return self._stats(kind).dim

    # ---- normalisation --------------------------------------------------------------------------------------
    def normalize(self, kind: str, x: np.ndarray, clip: bool = True) -> np.ndarray:
        """Raw values (..., D) -> normalised float32 in [-1, 1] (clipped values are counted in `clip_counts`)."""
        st = self._stats(kind)
        x = self._check_dims(kind, x)
        span = st.high - st.low
        safe = np.where(span > _EPS, span, 1.0)
        xn = np.where(span > _EPS, 2.0 * (x - st.low) / safe - 1.0, 0.0)
        if clip:
            outside = (xn < -1.0) | (xn > 1.0)
            self.clip_counts[kind] += int(outside.sum())
            xn = np.clip(xn, -1.0, 1.0)
        return xn.astype(np.float32)

    def unnormalize(self, kind: str, xn: np.ndarray) -> np.ndarray:
        """Normalised values (..., D) in [-1, 1] -> raw float32 values."""
        st = self._stats(kind)
        xn = self._check_dims(kind, xn)
        return ((xn + 1.0) / 2.0 * (st.high - st.low) + st.low).astype(np.float32)

    # ---- binning ------------------------------------------------------------------------------------------
    def bins_from_normalized(self, xn: np.ndarray) -> np.ndarray:
        """Normalised values in [-1, 1] -> local bin ids (int64) in [0, n_bins)."""
        idx = np.floor((np.clip(xn, -1.0, 1.0) + 1.0) / self.bin_width)
        return np.clip(idx, 0, self.n_bins - 1).astype(np.int64)

    def normalized_from_bins(self, bins: np.ndarray) -> np.ndarray:
        """Local bin ids -> bin centres in normalised units (float32)."""
        bins = np.asarray(bins)
        if bins.size and (bins.min() < 0 or bins.max() >= self.n_bins):
            raise ValueError(f"bin ids must lie in [0, {self.n_bins}), got values in [{bins.min()}, {bins.max()}]")
        return (-1.0 + (bins + 0.5) * self.bin_width).astype(np.float32)

    def zero_bins(self, kind: str) -> np.ndarray:
        """(D,) the local bin that holds the raw value 0 in each dimension, or -1 where there is none (0 outside the
        fitted range, or a dimension kept as is). A bin decodes to its centre, which lies up to half a bin from 0."""
        st = self._stats(kind)
        keep = st.keep if st.keep.size else np.zeros(st.dim, bool)
        inside = (st.low <= 0.0) & (0.0 <= st.high) & ~keep
        return np.where(inside, self.bins_from_normalized(self.normalize(kind, np.zeros(st.dim), clip=False)), -1)

    def exact_zero(self, kind: str, raw: np.ndarray, bins: np.ndarray) -> np.ndarray:
        """Raw values (..., D) decoded from `bins` (..., D), with every value of a zero bin (`zero_bins`) set to
        exactly 0: the experts' "no motion", which the bin's centre misses by up to half a bin on every step."""
        zero = np.asarray(bins) == self.zero_bins(kind)
        return np.where(zero, 0.0, raw).astype(np.float32)

    def encode(self, kind: str, x: np.ndarray) -> np.ndarray:
        """Raw values (..., D) -> local bin ids (..., D) int64."""
        return self.bins_from_normalized(self.normalize(kind, x))

    def decode(self, kind: str, bins: np.ndarray) -> np.ndarray:
        """Local bin ids (..., D) -> raw values at the bin centres (float32)."""
        return self.unnormalize(kind, self.normalized_from_bins(bins))

    # ---- persistence --------------------------------------------------------------------------------------
    def save(self, directory: str | Path) -> None:
        """Write config.json and stats.json (the statistics are never typed into code)."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        (d / CONFIG_FILE).write_text(json.dumps(to_dict(self.config), indent=2) + "\n")
        (d / STATS_FILE).write_text(json.dumps(self.stats_dict(), indent=2) + "\n")

    def stats_dict(self) -> dict:
        """Statistics as plain lists (float64 repr, exact on reload)."""
        return {
            k: {"low": s.low.tolist(), "high": s.high.tolist(), "keep": s.keep.tolist()} for k, s in self.stats.items()
        }

    @classmethod
    def load(cls, directory: str | Path) -> StateActionTokenizer:
        d = Path(directory)
        for name in (CONFIG_FILE, STATS_FILE):
            if not (d / name).is_file():
                raise FileNotFoundError(f"state/action tokenizer file missing: {d / name}")
        config = from_dict(StateActionConfig, json.loads((d / CONFIG_FILE).read_text()))
        raw = json.loads((d / STATS_FILE).read_text())
        stats = {
            k: Stats(low=np.asarray(v["low"], np.float64), high=np.asarray(v["high"], np.float64),
                     keep=np.asarray(v["keep"], bool))
            for k, v in raw.items()
        }
        return cls(config, stats)

    # ---- helpers ------------------------------------------------------------------------------------------
    def _stats(self, kind: str) -> Stats:
        if kind not in self.stats:
            raise KeyError(f"unknown kind {kind!r}; expected one of {BIN_KINDS}")
        return self.stats[kind]

    def _check_dims(self, kind: str, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, np.float64)
        if x.ndim == 0 or x.shape[-1] != self._stats(kind).dim:
            raise ValueError(f"expected {kind} of shape (..., {self._stats(kind).dim}), got {x.shape}")
        return x


def _widen(low: np.ndarray, high: np.ndarray, margin: float, min_span: float) -> tuple[np.ndarray, np.ndarray]:
    """[low, high] widened by margin * span on each side, then to at least `min_span`, keeping the centre."""
    span = high - low
    low, high = low - margin * span, high + margin * span
    extra = np.maximum(min_span - (high - low), 0.0) / 2.0
    return low - extra, high + extra
