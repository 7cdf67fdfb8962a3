"""Models of how a design bends: the reduced CasADi model and (lazily) the Exudyn model.

The rooms: ``reduced/`` (the Hencky chain in CasADi, solved by shooting Newton or IPOPT),
``exudyn/`` (the ANCF multibody model), ``batch/`` (the reduced model's equations for many
designs at once, compiled with Numba), ``reference/`` (independent references that only tests
and benchmarks use) and ``discretization`` (the one mesher that every model meshes with).

Every model follows the `Model` protocol: a design (with its winding) in, a `Shape` out, and a
`ModelCapabilities` record that says which options it takes, so that callers ask it rather than
inspect it. ``simulate(design, model="reduced", **config)`` is the one-call entry point;
``get_model`` returns a model object whose ``solve(design)`` (and, where
``capabilities.sweep``, ``sweep(design, windings)``) reuse the NLP built once per topology and
warm-start from the previous solution. Importing this package does not import CasADi or Exudyn;
solving does.
"""

from __future__ import annotations

from typing import Any, Protocol

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.models.reduced import ReducedConfig, ReducedModel
from cr_design.shape import ModelCapabilities, Shape

#: Names accepted by [`get_model`][cr_design.models.get_model] and ``cr-design simulate --model``.
MODELS = ("reduced", "exudyn")


class Model(Protocol):
    """What every model offers: a design (with its winding) in, a Shape out."""

    name: str
    """The model's name, as in `MODELS`."""
    capabilities: ModelCapabilities
    """Which options it takes."""

    def solve(self, design: Design, initial: Shape | None = None, *, direction: str = "wind") -> Shape:
        """Static equilibrium of ``design`` at ``design.winding_mm``; never raises on solver failure.

        ``direction`` (``"wind"`` or ``"release"``) picks the slip branch of a tendon with friction.
        """
        ...


def get_model(name: str = "reduced", **config_kwargs: Any) -> Any:
    """A model object by name; ``config_kwargs`` are the fields of its configuration.

    Raises:
        InputError: an unknown model name or configuration field.
    """
    if name == "reduced":
        try:
            return ReducedModel(ReducedConfig(**config_kwargs))
        except TypeError as exc:
            raise InputError(f"reduced model: {exc}".replace("ReducedConfig.__init__() ", "")) from None
    if name == "exudyn":
        from cr_design.models.exudyn.model import ExudynModel

        return ExudynModel(**config_kwargs)
    raise InputError(f"model: unknown model {name!r}; allowed: {', '.join(MODELS)}")


def simulate(design: Design, model: str = "reduced", *, direction: str = "wind", **config_kwargs: Any) -> Shape:
    """The equilibrium Shape of ``design`` at its winding (a fresh model, so a cold solve).

    ``direction`` is the slip branch with friction (``"wind"`` or ``"release"``; NOTES.md).
    """
    return get_model(model, **config_kwargs).solve(design, direction=direction)


__all__ = ["MODELS", "ModelCapabilities", "Model", "ReducedConfig", "ReducedModel", "get_model", "simulate"]
