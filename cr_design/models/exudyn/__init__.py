"""The high-fidelity model: the robot as an Exudyn ANCF multibody system, solved statically.

`config` (settings, no heavy imports) -> `build` (the cable rod, the disc guide points,
the tendons as ropes) and `rigid` (rigid discs) -> `ramp` (the load steps from a start
to the winding, the active set) and `friction` (capstan friction on Exudyn's own geometry)
-> `model` (`ExudynModel`). It shares with the reduced
model only the design, the mesher (`cr_design.models.discretization`) and the vocabulary of
outcomes, so that it can disagree with it. Importing this package does not import Exudyn.
"""
