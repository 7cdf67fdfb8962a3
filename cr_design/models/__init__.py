"""Models of how a design bends: the reduced CasADi model and (lazily) the Exudyn model.

``simulate(design, model="reduced", **config)`` is the one-call entry point; ``get_model`` returns
a model object whose ``solve(design)`` and (for the reduced model) ``sweep(design, windings)``
reuse the NLP built once per topology and warm-start from the previous solution. Importing this
package does not import CasADi or Exudyn; solving does.
"""

from __future__ import annotations

from typing import Any

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.models.reduced.config import ReducedConfig
from cr_design.models.reduced import ReducedModel
from cr_design.shape import Shape

#: Names accepted by :func:`get_model` and ``cr-design simulate --model``.
MODELS = ("reduced", "exudyn")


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
    solver = get_model(model, **config_kwargs)
    return solver.solve(design) if direction == "wind" else solver.solve(design, direction=direction)


__all__ = ["MODELS", "ReducedConfig", "ReducedModel", "get_model", "simulate"]
