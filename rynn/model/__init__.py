"""The unified model: backbone wrapper, action-attention mask, discrete and continuous heads, losses."""

from rynn.model.config import BackboneConfig, ContinuousHeadConfig, LossConfig, RynnConfig

__all__ = ["BackboneConfig", "ContinuousHeadConfig", "LossConfig", "RynnConfig", "RynnModel", "load_pretrained"]


def __getattr__(name: str):
    # RynnModel pulls in transformers; import it on first use so `rynn.model.config` stays light.
    if name == "RynnModel":
        from rynn.model.rynn_model import RynnModel

        return RynnModel
    if name == "load_pretrained":
        from rynn.model.pretrained import load_pretrained

        return load_pretrained
    raise AttributeError(f"module 'rynn.model' has no attribute {name!r}")
